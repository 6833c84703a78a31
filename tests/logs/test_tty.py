"""The scroll bar on a real pseudo-terminal: raw keys, the bar, and the terminal restored."""

from __future__ import annotations

import fcntl
import os
import re
import select
import struct
import subprocess
import termios
import time
from pathlib import Path

from logs.reader import LogReader
from tests.conftest import REPO
from tests.logs.conftest import DEX, synthetic_log


class Pty:
    def __init__(self, argv: list[str]) -> None:
        self.master, self.slave = os.openpty()
        fcntl.ioctl(self.slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
        self.before = termios.tcgetattr(self.slave)
        self.proc = subprocess.Popen(argv, cwd=REPO, stdin=self.slave, stdout=self.slave,
                                     stderr=self.slave, start_new_session=True)
        self.out = b""

    def read_until(self, pattern: str, timeout: float = 15.0) -> str:
        deadline = time.monotonic() + timeout
        rx = re.compile(pattern.encode())
        while time.monotonic() < deadline:
            # look only at what came after the last carriage return: the bar now
            if rx.search(self.out.rsplit(b"\r", 1)[-1]):
                return self.out.decode(errors="replace")
            ready, _, _ = select.select([self.master], [], [], 0.05)
            if ready:
                try:
                    self.out += os.read(self.master, 4096)
                except OSError:
                    break
        raise AssertionError(f"no {pattern!r} on the terminal; got {self.out[-300:]!r}")

    def send(self, data: bytes) -> None:
        os.write(self.master, data)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)
        os.close(self.master)
        os.close(self.slave)


def test_keys_drive_playback_and_the_terminal_is_restored(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=60, hz=20)
    t = Pty([*DEX, "play", str(log), "--paused", "--listen", "tcp/127.0.0.1:0", "--delay", "0"])
    try:
        t.read_until(r"0:00\.000 / 0:59\.950 x1 paused")
        assert not termios.tcgetattr(t.slave)[3] & termios.ECHO  # raw: keys are not echoed
        t.send(b"30\r")  # a typed time jumps there
        t.read_until(r"0:30\.000 / .* paused")
        t.send(b"\x1b[C\x1b[1;2C")  # +1 s, +10 s
        t.read_until(r"0:41\.000 / .* paused")
        t.send(b"\x1b[D")
        t.read_until(r"0:40\.000 / .* paused")
        t.send(b".")  # one message: the bar counts it, the time stays on it
        t.read_until(r"0:40\.000 / .* paused +1 msgs")
        t.send(b"\x1b[A\x1b[A")
        t.read_until(r"x4 paused")
        t.send(b" ")
        t.read_until(r"x4 playing")
        t.send(b"q")
        assert t.proc.wait(10) == 0
        after = termios.tcgetattr(t.slave)
        assert after[3] == t.before[3]  # echo and canonical mode are back
    finally:
        t.close()


def test_sigterm_restores_the_terminal(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=30, hz=20)
    t = Pty([*DEX, "play", str(log), "--listen", "tcp/127.0.0.1:0", "--delay", "0"])
    try:
        t.read_until(r"playing")
        t.proc.terminate()
        t.proc.wait(10)
        assert termios.tcgetattr(t.slave)[3] == t.before[3]
    finally:
        t.close()


def test_plain_lines_when_not_a_terminal(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "a.mcap", seconds=1, hz=50)
    r = subprocess.run([*DEX, "play", str(log), "--listen", "tcp/127.0.0.1:0", "--delay", "0",
                        "--rate", "4"], cwd=REPO, capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    assert "\x1b" not in r.stdout and "\r" not in r.stdout
    with LogReader(str(log)) as rd:
        n = sum(1 for _ in rd.messages())
    assert r.stdout.strip().splitlines()[-1] == f"played {n} messages"
