"""Benchmark of `dexlaunch up` (thesis 5.1): time until 12 modules are live, against 12 bare
`python -c 'import zenoh'` starts in the same run, and the supervisor's own CPU while idle.

Prints one JSON object. Goals: up_to_live / bare_starts <= 1.5 (the bare starts run at once,
the stricter reading; the one-by-one figure is printed too); supervisor idle CPU < 2% of a
core (compared against the mean CPU of one of its own modules, measured in the same window).
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import psutil
import yaml

REPO = Path(__file__).resolve().parents[1]
N = 12
ROUNDS = 5


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def bare_starts() -> float:
    """12 `python -c 'import zenoh'` started at once (as the launcher starts its modules)."""
    t0 = time.monotonic()
    procs = [subprocess.Popen([sys.executable, "-c", "import zenoh"]) for _ in range(N)]
    for p in procs:
        p.wait(timeout=60)
    return time.monotonic() - t0


def bare_starts_one_by_one() -> float:
    """The same 12, one after another: the other reading of "12 bare starts"."""
    t0 = time.monotonic()
    for _ in range(N):
        subprocess.run([sys.executable, "-c", "import zenoh"], check=True, timeout=60)
    return time.monotonic() - t0


def write_manifest(tmp: Path, port: int) -> Path:
    """N demo detectors at 10 Hz on one computer whose router listens on `port`."""
    man = tmp / f"bench{port}.yaml"
    man.write_text(yaml.safe_dump({
        "session": f"bench{port}",
        "computers": [{"name": "pc", "listen": [f"tcp/127.0.0.1:{port}"]}],
        "modules": [{"name": f"m{i}", "entry": "dexlaunch.demo:DemoDetector", "computer": "pc",
                     "params": {"rate_hz": 10}} for i in range(N)]}))
    return man


def up_once(tmp: Path, measure_idle_s: float = 0.0) -> dict[str, float]:
    man = write_manifest(tmp, free_port())
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "dexlaunch", "up", str(man), "--plain",
                             "--log-dir", str(tmp / "logs")], cwd=REPO, stdout=subprocess.PIPE,
                            text=True, bufsize=1)
    marks: dict[str, float] = {}
    running = 0
    done = threading.Event()

    def read() -> None:
        nonlocal running
        assert proc.stdout is not None
        for line in proc.stdout:
            now = time.monotonic()
            if "router on" in line:
                marks.setdefault("router", now - t0)
            elif ": running (pid" in line:
                running += 1
                if running == N:
                    marks["live"] = now - t0
                    done.set()

    threading.Thread(target=read, daemon=True).start()
    try:
        if not done.wait(60):
            raise SystemExit(f"only {running} of {N} modules came up within 60 s")
        out = {"live_s": marks["live"], "router_s": marks.get("router", float("nan"))}
        if measure_idle_s:
            time.sleep(1.0)  # let the start-up settle
            sup = psutil.Process(proc.pid)
            kids = sup.children()
            c0 = sup.cpu_times()
            k0 = [k.cpu_times() for k in kids]
            w0 = time.monotonic()
            time.sleep(measure_idle_s)
            c1, w1 = sup.cpu_times(), time.monotonic()
            k1 = [k.cpu_times() for k in kids]
            wall = w1 - w0
            out["supervisor_cpu_pct"] = 100 * (c1.user + c1.system - c0.user - c0.system) / wall
            out["module_cpu_pct_mean"] = 100 * sum(
                b.user + b.system - a.user - a.system for a, b in zip(k0, k1, strict=True)
            ) / wall / len(kids)
        return out
    finally:
        proc.send_signal(2)
        proc.wait(timeout=30)


def main() -> None:
    bare, serial, up, router = [], [], [], []
    idle: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for r in range(ROUNDS):  # interleaved, so both see the same machine load
            bare.append(bare_starts())
            serial.append(bare_starts_one_by_one())
            res = up_once(tmp, measure_idle_s=5.0 if r == ROUNDS - 1 else 0.0)
            up.append(res["live_s"])
            router.append(res["router_s"])
            idle.update({k: v for k, v in res.items() if "cpu" in k})
    med = lambda xs: sorted(xs)[len(xs) // 2]  # noqa: E731
    result = {
        "modules": N,
        "rounds": ROUNDS,
        "bare_import_zenoh_x12_s": round(med(bare), 3),
        "up_to_all_live_s": round(med(up), 3),
        "launcher_ready_s": round(med(router), 3),
        "up_vs_bare_ratio": round(med(up) / med(bare), 2),
        "goal_up_vs_bare_ratio_max": 1.5,
        "bare_import_zenoh_x12_one_by_one_s": round(med(serial), 3),
        "up_vs_bare_one_by_one_ratio": round(med(up) / med(serial), 2),
        "supervisor_idle_cpu_pct_of_core": round(idle["supervisor_cpu_pct"], 2),
        "module_idle_cpu_pct_mean": round(idle["module_cpu_pct_mean"], 2),
        "supervisor_vs_module_cpu_ratio": round(
            idle["supervisor_cpu_pct"] / max(idle["module_cpu_pct_mean"], 1e-9), 2),
        "goal_supervisor_cpu_pct_max": 2.0,
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
