"""`dexlaunch up` draws a live table on a terminal (a real pseudo-terminal here); --only."""

from __future__ import annotations

import os
import pty
import select
import subprocess
import time
from pathlib import Path

from tests.conftest import REPO, free_port
from tests.launch.helpers import PY, write_manifest


def up_on_a_terminal(man: Path, tmp_path: Path, *args: str) -> str:
    """`dexlaunch up MAN ARGS` on a real pseudo-terminal until it exits 0; all it drew."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([PY, "-m", "dexlaunch", "up", str(man), *args,
                             "--log-dir", str(tmp_path / "logs")], cwd=REPO, stdin=slave,
                            stdout=slave, stderr=slave)
    os.close(slave)
    out = b""
    deadline = time.monotonic() + 30
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([master], [], [], 0.2)
            if ready:
                try:
                    chunk = os.read(master, 65536)
                except OSError:  # the terminal closed: the launcher exited
                    break
                if not chunk:
                    break
                out += chunk
            elif proc.poll() is not None:
                break
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
        os.close(master)
    return out.decode(errors="replace")


def test_the_result_of_a_session_ending_module_is_shown_on_a_terminal(tmp_path: Path) -> None:
    """On a terminal module output goes to the log files, but what the module that ends the
    session printed (the simulator's scorecard) is shown once the table is gone."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    man = write_manifest(tmp_path / "result.yaml", "result", [{"name": "pc", "listen": [ep]}], [
        {"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc"},
        {"name": "scorer", "entry": "tests.launch.fault_modules:Crasher", "computer": "pc",
         "params": {"after_s": 1.0, "code": 0, "say": "SCORECARD 42 % in lane"}, "ends_session": True}])
    text = up_on_a_terminal(man, tmp_path)
    after_table = text.split("\x1b[H")[-1]
    assert "scorer | SCORECARD 42 % in lane" in after_table.split("\x1b[J", 1)[-1], text


def test_live_table_on_a_terminal(tmp_path: Path) -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    man = write_manifest(tmp_path / "tty.yaml", "tty", [{"name": "pc", "listen": [ep]}], [
        {"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc",
         "params": {"rate_hz": 10}},
        {"name": "left_out", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc"}])
    text = up_on_a_terminal(man, tmp_path, "--duration", "3.5", "--only", "tick")
    assert "\x1b[H" in text, text  # redrawn in place
    frames = text.split("\x1b[H")
    assert any("COMPUTER" in f and "tick" in f and ("running" in f or "degraded" in f)
               for f in frames), text
    assert "pc/tick: started pid" not in text  # no plain event lines on a terminal
    assert "left_out" not in text  # --only
