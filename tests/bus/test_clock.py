"""The module clock: wall time live, log time while playback publishes dex/clock."""

from __future__ import annotations

import time

import topics.clock as clock_mod
from topics.clock import Clock, ManualClock
from topics.messages import Clock as ClockMsg


def test_wall_time_without_playback() -> None:
    c = Clock()
    before = time.time_ns()
    assert before <= c.now_ns() <= time.time_ns()
    assert not c.is_log_time


def test_log_time_advances_at_rate_and_stops_when_paused() -> None:
    c = Clock()
    c.on_clock(ClockMsg(stamp=1_000_000_000, rate=2.0))
    assert c.is_log_time
    t0 = c.now_ns()
    time.sleep(0.05)
    t1 = c.now_ns()
    wall = 0.05e9
    assert 1_000_000_000 <= t0 < t1
    assert t1 - t0 >= 2 * wall * 0.9  # twice as fast as the wall clock
    c.on_clock(ClockMsg(stamp=5_000_000_000, rate=1.0, paused=True))
    a = c.now_ns()
    time.sleep(0.02)
    assert c.now_ns() == a == 5_000_000_000


def test_wall_time_returns_when_playback_stops(monkeypatch) -> None:
    monkeypatch.setattr(clock_mod, "LOG_CLOCK_TIMEOUT_S", 0.05)
    c = Clock()
    c.on_clock(ClockMsg(stamp=42))
    time.sleep(0.1)
    assert not c.is_log_time
    assert c.now_ns() > 10**18  # wall time again, not 42 + a little


def test_manual_clock() -> None:
    c = ManualClock(7)
    assert c.now_ns() == 7
    c.set(9)
    assert c.now_ns() == 9
