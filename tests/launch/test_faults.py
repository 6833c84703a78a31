"""Faults under a real launcher: kill -9, a crash loop, a hung event loop; then Ctrl-C."""

from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path

import pytest

from dexlaunch.session_view import collect
from tests.conftest import free_port
from tests.launch.helpers import (
    LauncherProc,
    running,
    session_processes,
    wait_until,
    write_manifest,
)

# The killed ticker's data gap (its backoff plus a restart) must outlast the listener's 0.3 s
# input timeout, or a fast zygote restart (5-20 ms) leaves the listener no timeout to count.
TICK_BACKOFF = 0.5
LISTEN_TIMEOUT = 0.3


def backoffs(text: str, module: str) -> list[tuple[float, float]]:
    """(announced backoff, seconds from that line to the next start) for each restart of
    `module`, from the launcher's HH:MM:SS.mmm stamps."""
    def secs(stamp: str) -> float:
        h, m, sec = stamp.split(":")
        return int(h) * 3600 + int(m) * 60 + float(sec)

    out, said = [], None
    for line in text.splitlines():
        if f" pc/{module}: " not in line:
            continue
        stamp = secs(line.split()[0])
        if (hit := re.search(r"restart in ([0-9.]+) s", line)) is not None:
            said = (float(hit.group(1)), stamp)
        elif "started pid" in line and said is not None:
            out.append((said[0], stamp - said[1]))
            said = None
    return out


def tick_manifest(path: Path, more_modules: str) -> Path:
    """A one-computer manifest (line 6 on: a ticker, then `more_modules`) on a free port."""
    path.write_text(f"""session: {path.stem}
computers:
  - name: pc
    listen: [tcp/127.0.0.1:{free_port()}]
modules:
  - name: tick
    entry: tests.bus.sample_modules:Ticker
    computer: pc
""" + more_modules)
    return path


def rows_by_name(ep: str) -> dict[str, object]:
    return {r.module: r for r in collect([ep], wait_s=1.1).rows}


def test_kill9_crash_loop_watchdog_then_sigint(tmp_path: Path) -> None:
    port = free_port()
    ep = f"tcp/127.0.0.1:{port}"
    fast = {"policy": "on-failure", "max_restarts": 5, "window_s": 60, "backoff_s": TICK_BACKOFF}
    man = write_manifest(tmp_path / "faults.yaml", f"faults{port}", [{"name": "pc", "listen": [ep]}], [
        {"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc",
         "params": {"rate_hz": 20}, "restart": fast},
        {"name": "listener", "entry": "tests.launch.fault_modules:Listener", "computer": "pc",
         "timeouts": {"dex/detect/ticker/lines": LISTEN_TIMEOUT}},
        {"name": "crasher", "entry": "tests.launch.fault_modules:Crasher", "computer": "pc",
         "params": {"after_s": 0.2}, "restart": {**fast, "max_restarts": 2, "backoff_s": 0.1}},
        {"name": "hanger", "entry": "tests.launch.fault_modules:Hanger", "computer": "pc",
         "params": {"after_s": 1.5}, "watchdog_s": 1.0, "restart": {**fast, "backoff_s": 0.2}},
    ], grace_s=2.0)
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line(r"pc/tick: running", 20), la.text()
        assert la.wait_line(r"pc/listener: running", 20), la.text()
        rows = wait_until(lambda: (r := rows_by_name(ep)).get("listener") and
                          not r["listener"].stale_inputs and r, 10)
        assert rows, f"listener never read the ticker:\n{la.text()}"
        listener_pid = rows["listener"].pid
        tick_pid = la.started()["tick"][0]

        # kill -9: restarted within 1 s plus its backoff; the listener sees only a timeout.
        os.kill(tick_pid, signal.SIGKILL)
        killed = time.monotonic()
        m = la.wait_line(r"pc/tick: started pid (\d+)", 1.0 + TICK_BACKOFF + 0.5, after=killed)
        assert m and int(m.group(1)) != tick_pid, la.text()
        restart_s = [t for t, line in la.lines if line.endswith(f"started pid {m.group(1)}")][0]
        assert restart_s - killed <= 1.0 + TICK_BACKOFF, (restart_s - killed, la.text())
        rows = wait_until(lambda: (r := rows_by_name(ep)).get("listener") and
                          r["listener"].timeouts > 0 and not r["listener"].stale_inputs and r, 10)
        assert rows, la.text()
        assert rows["listener"].pid == listener_pid and rows["listener"].restarts == 0

        # The crash loop ends after max_restarts and shows as failed in ps.
        assert la.wait_line(r"pc/crasher: .*gave up after 2 restarts", 20), la.text()
        rows = wait_until(lambda: (r := rows_by_name(ep)).get("crasher") and
                          r["crasher"].state == "failed" and r, 5)
        assert rows and rows["crasher"].restarts == 2, la.text()
        # Each restart waited its whole backoff (the launcher's own timestamps), although the
        # dead copy's liveliness token goes during it.
        waits = backoffs(la.text(), "crasher")
        assert len(waits) == 2 and all(waited >= said - 0.002 for said, waited in waits), (waits, la.text())

        # The hung module is killed by its watchdog and restarted.
        assert la.wait_line(r"pc/hanger: watchdog: no heartbeat", 15), la.text()
        assert wait_until(lambda: len(la.started().get("hanger", [])) >= 2, 5), la.text()

        # The others kept running all along.
        rows = rows_by_name(ep)
        assert rows["listener"].pid == listener_pid and rows["listener"].state == "running"
        assert rows["tick"].pid == int(m.group(1)) and rows["tick"].state == "degraded"  # no context

        # Ctrl-C: everything stops, the exit code says modules failed, no process is left.
        code = la.stop(signal.SIGINT)
        assert code == 1, la.text()
        pids = [p for ps in la.started().values() for p in ps]
        assert len(pids) >= 7
        assert wait_until(lambda: not any(running(p) for p in pids), 5), la.text()
        assert wait_until(lambda: session_processes(la.mark) == [], 5), session_processes(la.mark)
    finally:
        la.close()


@pytest.mark.parametrize("how", ["zygote", "exec"])
def test_sigkill_of_the_launcher_leaves_no_orphans(tmp_path: Path, how: str) -> None:
    port = free_port()
    ep = f"tcp/127.0.0.1:{port}"
    man = write_manifest(tmp_path / "orphans.yaml", f"orph{port}", [{"name": "pc", "listen": [ep]}], [
        {"name": f"t{i}", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc",
         "params": {"rate_hz": 5}} for i in range(3)])
    la = LauncherProc(man, *(["--no-zygote"] if how == "exec" else []), log_dir=tmp_path / "logs")
    try:
        assert wait_until(lambda: la.text().count(": running") == 3, 20), la.text()
        pids = [p for ps in la.started().values() for p in ps]
        assert all(running(p) for p in pids)
        la.stop(signal.SIGKILL)
        assert wait_until(lambda: not any(running(p) for p in pids), 5), \
            [p for p in pids if running(p)]
        assert wait_until(lambda: session_processes(la.mark) == [], 5), session_processes(la.mark)
    finally:
        la.close()


@pytest.mark.parametrize("how", ["zygote", "exec"])
def test_bad_manifest_starts_nothing_and_names_the_line(tmp_path: Path, how: str) -> None:
    """With a zygote, it checks the entries and parameters; without, the launcher does."""
    import subprocess

    from tests.conftest import REPO
    from tests.launch.helpers import PY

    man = tick_manifest(tmp_path / "bad.yaml", """\
  - name: tick
    entry: tests.bus.sample_modules:Ticker
    computer: pc
    params: {rate_hz: fast}
  - name: ghost
    entry: tests.bus.sample_modules:Ghost
    computer: nowhere
""")
    out = subprocess.run([PY, "-m", "dexlaunch", "up", str(man), "--plain", "--duration", "5",
                          *(["--no-zygote"] if how == "exec" else [])],
                         cwd=REPO, capture_output=True, text=True, timeout=30)
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert "started pid" not in out.stdout and "router on" not in out.stdout
    for line, what in ((9, "duplicate module name"), (12, "rate_hz"), (14, "Ghost"),
                       (15, "unknown computer")):
        assert any(f"bad.yaml:{line}:" in ln and what in ln for ln in out.stderr.splitlines()), \
            (line, what, out.stderr)


@pytest.mark.parametrize("how", ["zygote", "exec"])
def test_a_missing_calibration_file_starts_nothing(tmp_path: Path, how: str) -> None:
    """A module's preflight (here a detector's calibration file) is checked for the modules this
    computer starts, before any starts; a module left out by --only is not held against it."""
    import subprocess

    from tests.conftest import REPO
    from tests.launch.helpers import PY

    man = tick_manifest(tmp_path / "cal.yaml", f"""\
  - name: rake
    entry: modules.rake_edge.node:RakeEdgeNode
    computer: pc
    params: {{camera: front_left, calibration: {tmp_path / 'nope.yaml'}}}
""")

    def up(*extra: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([PY, "-m", "dexlaunch", "up", str(man), "--plain", "--duration", "1",
                               "--log-dir", str(tmp_path / "logs"), *extra,
                               *(["--no-zygote"] if how == "exec" else [])],
                              cwd=REPO, capture_output=True, text=True, timeout=60)

    out = up()
    assert out.returncode == 2, out.stdout + out.stderr
    assert "started pid" not in out.stdout and "router on" not in out.stdout
    assert any("cal.yaml:12:" in ln and "nope.yaml: cannot read" in ln for ln in out.stderr.splitlines()), \
        out.stderr
    assert up("--only", "tick").returncode == 0  # rake is not started, so its file is not needed
    assert subprocess.run([PY, "-m", "dexlaunch", "check", str(man)], cwd=REPO, capture_output=True,
                          timeout=60).returncode == 0  # `check` is not on the module's computer


def test_modules_still_restart_when_the_zygote_is_gone(tmp_path: Path) -> None:
    import psutil

    from dexlaunch.supervisor.zygote import ZYGOTE_NAME

    ep = f"tcp/127.0.0.1:{free_port()}"
    man = write_manifest(tmp_path / "zyg.yaml", "zyg", [{"name": "pc", "listen": [ep]}], [
        {"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc",
         "restart": {"backoff_s": 0.1}}])
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line("pc/tick: running", 20), la.text()
        modules = {p for ps in la.started().values() for p in ps}
        zygotes = [c for c in psutil.Process(la.proc.pid).children()
                   if c.name() == ZYGOTE_NAME and c.pid not in modules]
        assert len(zygotes) == 1
        zygotes[0].kill()
        assert wait_until(lambda: not running(zygotes[0].pid), 5)
        killed = time.monotonic()
        os.kill(la.started()["tick"][0], signal.SIGKILL)
        assert la.wait_line(r"pc/tick: running", 20, after=killed), la.text()
        new = la.started()["tick"][-1]
        assert "topics.runtime" in " ".join(psutil.Process(new).cmdline())  # a fresh interpreter
        assert la.stop(signal.SIGINT) == 1  # the kill -9 was a failure
    finally:
        la.close()


def test_the_launcher_never_imports_module_code(tmp_path: Path) -> None:
    """The zygote imports the entry module (to check its parameters, then to fork it); the
    launcher does not, and a bad parameter it reports still names its line."""
    import subprocess

    from tests.conftest import REPO
    from tests.launch.helpers import PY
    from tests.launch.import_probe import PROBE_VAR

    probe = tmp_path / "imports.txt"
    ep = f"tcp/127.0.0.1:{free_port()}"
    mods = [{"name": f"p{i}", "entry": "tests.launch.import_probe:Probe", "computer": "pc"}
            for i in range(2)]
    good = write_manifest(tmp_path / "good.yaml", "probe", [{"name": "pc", "listen": [ep]}], mods)
    env = {**os.environ, PROBE_VAR: str(probe)}
    out = subprocess.run([PY, "-m", "dexlaunch", "up", str(good), "--plain", "--duration", "1.5"],
                         cwd=REPO, capture_output=True, text=True, timeout=30, env=env)
    assert out.returncode == 0, out.stdout + out.stderr
    importers = [ln.split() for ln in probe.read_text().splitlines()]
    assert len(importers) == 1, importers  # once, in the zygote; the forks inherit it
    zygote_pid = int(importers[0][0])
    started = [int(m.group(1)) for m in re.finditer(r"started pid (\d+)", out.stdout)]
    assert len(started) == 2 and zygote_pid not in started

    bad = write_manifest(tmp_path / "bad.yaml", "probe", [{"name": "pc", "listen": [ep]}],
                         [{**mods[0], "params": {"level": "high"}}])
    probe.unlink()
    out = subprocess.run([PY, "-m", "dexlaunch", "up", str(bad), "--plain", "--duration", "1.5"],
                         cwd=REPO, capture_output=True, text=True, timeout=30, env=env)
    assert out.returncode == 2 and "started pid" not in out.stdout
    line = next(i for i, ln in enumerate(bad.read_text().splitlines(), 1) if "level:" in ln)
    assert f"{bad}:{line}: modules[0].params.level" in out.stderr, out.stderr
    assert len(probe.read_text().splitlines()) == 1  # the zygote's import, not the launcher's


def test_a_zygote_that_dies_checking_leaves_the_check_to_the_launcher(tmp_path: Path) -> None:
    import subprocess

    from tests.conftest import REPO
    from tests.launch.helpers import PY
    from tests.launch.import_probe import KILL_ZYGOTE_VAR, PROBE_VAR

    probe = tmp_path / "imports.txt"
    ep = f"tcp/127.0.0.1:{free_port()}"
    man = write_manifest(tmp_path / "m.yaml", "probe", [{"name": "pc", "listen": [ep]}], [
        {"name": "p", "entry": "tests.launch.import_probe:Probe", "computer": "pc"}])
    env = {**os.environ, PROBE_VAR: str(probe), KILL_ZYGOTE_VAR: "1"}
    out = subprocess.run([PY, "-m", "dexlaunch", "up", str(man), "--plain", "--duration", "1.5"],
                         cwd=REPO, capture_output=True, text=True, timeout=30, env=env)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "the zygote did not answer" in out.stdout
    assert re.search(r"pc/p: running \(pid \d+\)", out.stdout), out.stdout
    # The zygote (died), the launcher (checked), the module (a fresh interpreter).
    assert len(probe.read_text().splitlines()) == 3


def test_a_launcher_with_threads_forks_no_zygote() -> None:
    """Forking a process that has threads is not safe: the zygote is a fork of the launcher
    only while the launcher is single-threaded; otherwise fork() refuses, with the reason."""
    import subprocess

    from tests.conftest import REPO
    from tests.launch.helpers import PY

    code = """
import threading
from dexlaunch.supervisor.forked import Zygote
ev = threading.Event()
threading.Thread(target=ev.wait, daemon=True).start()
try:
    Zygote.fork()
except OSError as exc:
    print("refused:", exc)
else:
    print("forked")
ev.set()
"""
    out = subprocess.run([PY, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=30)
    assert out.stdout.strip() == "refused: the launcher has 2 threads; forking it is not safe", \
        out.stdout + out.stderr
