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
from tests.bus.conftest import Peer, hub, peer  # noqa: F401 - fixtures shared with the bus tests
from tests.conftest import REPO
from topics import codec
from topics.messages import LineFit, LineReport, Message, RoadContext

DEX = [sys.executable, "-m", "dexlaunch"]


def dexlaunch(*args: str, timeout: float = 60, **kw) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*DEX, *args], cwd=REPO, capture_output=True, text=True,
                          timeout=timeout, **kw)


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


def wait_until(pred: Callable[[], bool], timeout: float, step: float = 0.02) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(step)
    return pred()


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
