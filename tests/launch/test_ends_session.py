"""A module marked `ends_session` ends the whole session when it exits cleanly (the simulated
stack ends with its scorecard); a failure of it is still handled by its restart policy."""

from __future__ import annotations

from pathlib import Path

from tests.conftest import free_port
from tests.launch.helpers import LauncherProc, session_processes, wait_until, write_manifest


def manifest(tmp_path: Path, code: int) -> tuple[Path, str]:
    port = free_port()
    ep = f"tcp/127.0.0.1:{port}"
    man = write_manifest(tmp_path / "ends.yaml", f"ends{port}", [{"name": "pc", "listen": [ep]}], [
        {"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc"},
        {"name": "finisher", "entry": "tests.launch.fault_modules:Crasher", "computer": "pc",
         "params": {"after_s": 1.0, "code": code}, "ends_session": True,
         "restart": {"policy": "on-failure", "max_restarts": 1, "window_s": 60, "backoff_s": 0.1}},
    ], grace_s=2.0)
    return man, ep


def test_clean_exit_of_an_ending_module_stops_the_session(tmp_path: Path) -> None:
    man, _ep = manifest(tmp_path, code=0)
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line(r"pc/finisher: finished: ending the session", 30), la.text()
        assert la.proc.wait(timeout=20) == 0, la.text()
        assert "pc/tick" in la.text() and "stopped" in la.text()
        assert wait_until(lambda: not session_processes(la.mark), 5), "processes left behind"
    finally:
        la.close()


def test_a_failing_ending_module_is_restarted_by_policy(tmp_path: Path) -> None:
    man, _ep = manifest(tmp_path, code=3)
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        # max_restarts 1: started twice, then given up on; the session goes on.
        assert wait_until(lambda: len(la.started().get("finisher", [])) == 2, 30), la.text()
        assert la.wait_line(r"pc/finisher: .*(gave up|giving up|failed)", 20), la.text()
        assert la.proc.poll() is None, "the session ended on a failure"
        assert "ending the session" not in la.text()
        assert la.stop() == 1  # a module failed
    finally:
        la.close()
