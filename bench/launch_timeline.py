"""The timeline of one `dexlaunch up` of bench/launch.py's 12 modules (thesis 5.1): where the
start-up time goes, process by process.

Runs `dexlaunch up` with $DEX_LAUNCH_TRACE set (dexlaunch/trace.py), waits until every module
is live, stops it, and prints each mark as `wall ms since the Popen, pid, CPU ms of that
process so far, label`, then a summary per stage (a forked module's CPU counts from its fork).
`python bench/launch_timeline.py [--runs N] [--json] [--no-zygote] [--env K=V]`; with --runs N
the summary holds each figure's median over the runs.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from launch import REPO, N, free_port, write_manifest  # noqa: E402

TRACE = "DEX_LAUNCH_TRACE"


def one_up(tmp: Path, extra: list[str], env: dict[str, str]) -> list[tuple[float, int, float, str]]:
    man = write_manifest(tmp, free_port())
    trace = tmp / f"trace{time.monotonic_ns()}.txt"
    t0 = time.monotonic_ns()
    proc = subprocess.Popen([sys.executable, "-m", "dexlaunch", "up", str(man), "--plain",
                             "--log-dir", str(tmp / "logs"), *extra], cwd=REPO,
                            stdout=subprocess.PIPE, text=True, bufsize=1,
                            env={**os.environ, **env, TRACE: str(trace)})
    try:
        running = 0
        assert proc.stdout is not None
        deadline = time.monotonic() + 60
        for line in proc.stdout:
            running += ": running (pid" in line
            if running == N or time.monotonic() > deadline:
                break
        if running < N:
            raise SystemExit(f"only {running} of {N} modules came up")
    finally:
        proc.send_signal(2)
        proc.wait(timeout=30)
    rows = []
    for line in trace.read_text().splitlines():
        ns, pid, cpu, label = line.split(" ", 3)
        rows.append(((int(ns) - t0) / 1e6, int(pid), int(cpu) / 1e6, label))
    rows.sort()
    # Only the marks up to the last module going live. (A forked module's CPU clock starts
    # at 0: it is a new process.)
    last = max(i for i, r in enumerate(rows) if r[3].startswith("launcher: token"))
    return rows[:last + 1]


def stages(rows: list[tuple[float, int, float, str]]) -> dict[str, float]:
    """The figures that make the critical path, in ms since the Popen of `dexlaunch up`.

    Per-module marks ("module m3: session open", "launcher: token m3 cpu=9.1") are summed up
    as the first and the last of their kind; the modules' CPU figures are means over them.
    The other marks also give the CPU that their process had used by then.
    """
    out: dict[str, float] = {}
    per_module: dict[str, list[float]] = defaultdict(list)
    cpu: dict[str, list[float]] = defaultdict(list)
    steps: dict[int, dict[str, float]] = defaultdict(dict)
    for t, pid, c, label in rows:
        if m := re.fullmatch(r"module (\S+): (.+)", label):
            per_module[f"module {m[2]}"].append(t)
            steps[pid][m[2]] = c
        elif m := re.fullmatch(r"launcher: (token|spawn|pid) (\S+)(?: cpu=([\d.]+))?", label):
            per_module[f"launcher: {m[1]}"].append(t)
            if m[3]:
                cpu["module CPU fork -> token seen"].append(float(m[3]))
        elif label == "zygote: fork" or label == "child start":
            per_module[label].append(t)
        else:
            out.setdefault(label, round(t, 1))
            out.setdefault(f"{label} [CPU of that process]", round(c, 1))
    for kind, ts in per_module.items():
        out[f"{kind} (first)"] = round(min(ts), 1)
        out[f"{kind} (last)"] = round(max(ts), 1)
    for st in steps.values():
        for a, b in (("forked", "entry loaded"), ("entry loaded", "session open")):
            if a in st and b in st:
                cpu[f"module CPU {a} -> {b}"].append(st[b] - st[a])
        if "session open" in st:
            cpu["module CPU fork -> session open"].append(st["session open"])
    for k, v in cpu.items():
        out[f"{k}, mean"] = round(statistics.mean(v), 2)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--no-zygote", action="store_true")
    ap.add_argument("--env", action="append", default=[], metavar="K=V",
                    help="extra environment for `dexlaunch up` (and so its modules)")
    a = ap.parse_args()
    env = dict(kv.split("=", 1) for kv in a.env)
    extra = ["--no-zygote"] if a.no_zygote else []
    summaries = []
    with tempfile.TemporaryDirectory() as d:
        for _ in range(a.runs):
            rows = one_up(Path(d), extra, env)
            summaries.append(stages(rows))
    if a.runs == 1 and not a.json:
        for t, pid, cpu, label in rows:
            print(f"{t:8.1f} ms  {pid:>7}  cpu {cpu:7.1f} ms  {label}")
        print()
    keys = list(summaries[-1])
    med = {k: round(statistics.median(s[k] for s in summaries if k in s), 1) for k in keys}
    if a.json:
        print(json.dumps(med))
    else:
        for k, v in sorted(med.items(), key=lambda kv: ("CPU" in kv[0], kv[1])):
            print(f"{v:8.1f}  {k}")


if __name__ == "__main__":
    main()
