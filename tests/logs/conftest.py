"""Fixtures of the log tests: a bus hub, peer publishers, and `dexlaunch` as a real process."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from logs.mcapfile import McapLogWriter
from logs.meta import schema_json
from tests.cli import dexlaunch  # noqa: F401 - the log tests import it from here
from tests.conftest import REPO
from topics import codec
from topics.messages import LineFit, LineReport, Message, RoadContext

DEX = [sys.executable, "-m", "dexlaunch"]


class Proc:
    """A `dexlaunch` (or other) process whose output is collected in the background."""

    def __init__(self, argv: list[str], **kw) -> None:
        self.proc = subprocess.Popen(argv, cwd=REPO, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, **kw)

    def finish(self, timeout: float = 30) -> tuple[int, str, str]:
        out, err = self.proc.communicate(timeout=timeout)
        return self.proc.returncode, out, err

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.communicate(timeout=10)


@pytest.fixture
def procs() -> Iterator[Callable[..., Proc]]:
    made: list[Proc] = []

    def start(argv: list[str], **kw) -> Proc:
        p = Proc(argv, **kw)
        made.append(p)
        return p

    yield start
    for p in made:
        p.kill()


def line_report(i: int) -> LineReport:
    return LineReport(stamp=i, source="test", fits=[
        LineFit(a=0.001 * i, b=0.01, c=-1.8 + 0.01 * i, confidence=0.5, valid_length=20.0)])


T0 = 1_700_000_000_000_000_000


def write_log(path: Path, items: list[tuple[str, int, Message]], **kw) -> Path:
    """A real MCAP file of (topic, log_time, message)."""
    w = McapLogWriter(str(path), **kw)
    for topic, t, msg in items:
        ch = w.channel(topic, msg.SCHEMA, schema_data=schema_json(msg.SCHEMA))
        w.write(ch, t, msg.stamp, codec.encode(msg))
    w.close()
    return path


def synthetic_log(path: Path, seconds: float = 10.0, hz: float = 50.0, **kw) -> Path:
    """Reports at `hz` and a context at hz/5, with a 0.8 s hole in the contexts at 40-80 %."""
    n = int(seconds * hz)
    items: list[tuple[str, int, Message]] = []
    for i in range(n):
        t = T0 + int(i * 1e9 / hz)
        items.append(("dex/detect/peer/lines", t, line_report(i + 1)))
        if i % 5 == 0 and not (0.4 * n <= i < 0.48 * n):
            items.append(("dex/tracker/context", t + 1, RoadContext(stamp=t, lane_width=3.0 + i / n)))
    return write_log(path, items, **kw)


class Publisher:
    """tests/logs/publisher.py as a real process."""

    def __init__(self, kind: str, ep: str, count: int, rate: float, key: str = "") -> None:
        argv = [sys.executable, "-m", "tests.logs.publisher", kind, "--connect", ep,
                "--count", str(count), "--rate", str(rate)]
        if key:
            argv += ["--key", key]
        self.proc = subprocess.Popen(argv, cwd=REPO, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, bufsize=1)

    def expect(self, word: str, timeout: float = 20.0) -> None:
        assert self.proc.stdout is not None
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if line.strip() == word:
                return
            if not line and self.proc.poll() is not None:
                raise AssertionError(f"publisher exited ({self.proc.returncode}) before {word!r}")
        raise AssertionError(f"publisher did not say {word!r} within {timeout} s")

    def send(self, word: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(word + "\n")
        self.proc.stdin.flush()

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.send("quit")
                self.proc.wait(timeout=1)
            except (BrokenPipeError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait(timeout=5)


@pytest.fixture
def publishers() -> Iterator[Callable[..., Publisher]]:
    made: list[Publisher] = []

    def make(*args, **kw) -> Publisher:
        p = Publisher(*args, **kw)
        made.append(p)
        return p

    yield make
    for p in made:
        p.close()


class Statuses(list):
    """ModuleStatus messages of modules whose name starts with `prefix`, as they arrive."""

    def __init__(self, bus, prefix: str) -> None:
        super().__init__()
        self.prefix = prefix
        self.sub = bus.session.declare_subscriber("dex/status/*", self._on)

    def _on(self, sample) -> None:
        from topics.messages import ModuleStatus

        try:
            msg = codec.decode(ModuleStatus, sample.payload.to_bytes())
        except codec.DecodeError:
            return
        if msg.module.startswith(self.prefix):
            self.append(msg)

    def modules(self) -> set[str]:
        return {m.module for m in self}
