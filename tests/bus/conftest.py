from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator

import pytest

from tests.conftest import REPO


class Peer:
    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "tests.bus.peer", *args], cwd=REPO, stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, text=True, bufsize=1,
        )

    def wait_for(self, word: str, timeout: float = 15.0) -> None:
        deadline = time.monotonic() + timeout
        assert self.proc.stdout is not None
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if line.strip() == word:
                return
            if not line and self.proc.poll() is not None:
                raise AssertionError(f"peer exited with {self.proc.returncode} before {word!r}")
        raise AssertionError(f"peer did not say {word!r} within {timeout} s")

    def send(self, cmd: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(cmd + "\n")
        self.proc.stdin.flush()

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.send("quit")
                self.proc.wait(timeout=5)
            except (BrokenPipeError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait(timeout=5)


@pytest.fixture
def peer() -> Iterator[type[Peer]]:
    made: list[Peer] = []

    def make(*args: str) -> Peer:
        p = Peer(*args)
        made.append(p)
        return p

    yield make  # type: ignore[misc]
    for p in made:
        p.close()
