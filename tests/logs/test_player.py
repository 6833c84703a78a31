"""The player's timeline: original timing, pause, seek by the index, rate and step."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from logs.keys import Act, Action
from logs.player import Player, PlayOptions
from logs.reader import LogReader, Record
from tests.conftest import start_thread, wait_until
from tests.logs.conftest import T0, synthetic_log


class Sink:
    def __init__(self) -> None:
        self.got: list[tuple[float, Record]] = []

    def __call__(self, rec: Record) -> None:
        self.got.append((time.monotonic(), rec))


def test_timing_follows_the_log_at_rate_2(tmp_path: Path) -> None:
    path = synthetic_log(tmp_path / "a.mcap", seconds=1.0, hz=50)
    with LogReader(str(path)) as r:
        sink = Sink()
        p = Player([r], sink, lambda k: k == "dex/detect/peer/lines", PlayOptions(rate=2.0))
        th, _stop = start_thread(p.run)
        th.join(10)
    assert len(sink.got) == 50
    wall = np.diff([w for w, _ in sink.got])
    log = np.diff([rec.log_time for _, rec in sink.got]) / 1e9 / 2.0
    # The median is robust to a loaded machine's stalls (the p95 goal is checked end to end in
    # test_roundtrip); the whole span shows the rate, a stall does not accumulate.
    assert np.median(np.abs(wall - log)) < 0.001
    assert abs(wall.sum() - log.sum()) < 0.02


def test_seek_step_pause_and_jump(tmp_path: Path) -> None:
    path = synthetic_log(tmp_path / "a.mcap", seconds=30, hz=50, chunk_bytes=8192)
    with LogReader(str(path)) as r:
        sink = Sink()
        p = Player([r], sink, lambda k: k == "dex/detect/peer/lines",
                   PlayOptions(paused=True, start_s=10.0))
        th, stop = start_thread(p.run)
        try:
            time.sleep(0.2)
            assert sink.got == [] and p.position() == T0 + 10 * 10**9  # paused: nothing sent
            p.commands.put(Action(Act.STEP))
            assert wait_until(lambda: len(sink.got) == 1, 5)
            assert sink.got[0][1].log_time == T0 + 10 * 10**9
            p.commands.put(Action(Act.JUMP, 25.0))
            p.commands.put(Action(Act.STEP))
            assert wait_until(lambda: len(sink.got) == 2, 5)
            assert sink.got[1][1].log_time == T0 + 25 * 10**9
            before = r.chunks_read
            p.commands.put(Action(Act.SEEK, -10.0))
            p.commands.put(Action(Act.STEP))
            assert wait_until(lambda: len(sink.got) == 3, 5)
            assert sink.got[2][1].log_time == T0 + 15 * 10**9  # 10 s back from the stepped message
            assert r.chunks_read - before <= 2  # the seek used the index
            p.commands.put(Action(Act.FASTER))
            p.commands.put(Action(Act.TOGGLE_PAUSE))
            assert wait_until(lambda: len(sink.got) >= 13, 5)
            assert p.rate == 2.0 and not p.paused
        finally:
            stop.set()
            th.join(5)


def test_loop_starts_again(tmp_path: Path) -> None:
    path = synthetic_log(tmp_path / "a.mcap", seconds=0.2, hz=50)
    with LogReader(str(path)) as r:
        sink = Sink()
        p = Player([r], sink, lambda k: k == "dex/detect/peer/lines", PlayOptions(rate=8, loop=True))
        th, stop = start_thread(p.run)
        assert wait_until(lambda: len(sink.got) >= 25, 10)
        stop.set()
        th.join(5)
    times = [rec.log_time for _, rec in sink.got]
    assert times[10] == times[0]  # the 11th message is the first again
