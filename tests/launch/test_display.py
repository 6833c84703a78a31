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


def test_live_table_on_a_terminal(tmp_path: Path) -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    man = write_manifest(tmp_path / "tty.yaml", "tty", [{"name": "pc", "listen": [ep]}], [
        {"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc",
         "params": {"rate_hz": 10}},
        {"name": "left_out", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc"}])
    master, slave = pty.openpty()
    proc = subprocess.Popen([PY, "-m", "dexlaunch", "up", str(man), "--duration", "3.5", "--only", "tick",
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
    text = out.decode(errors="replace")
    assert "\x1b[H" in text, text  # redrawn in place
    frames = text.split("\x1b[H")
    assert any("COMPUTER" in f and "tick" in f and ("running" in f or "degraded" in f)
               for f in frames), text
    assert "pc/tick: started pid" not in text  # no plain event lines on a terminal
    assert "left_out" not in text  # --only
