"""Playback publishes the log time on dex/clock, so modules run on it (topics/clock.py)."""

from __future__ import annotations

from pathlib import Path

from tests.logs.conftest import T0, dexlaunch, synthetic_log
from topics import codec
from topics.clock import Clock
from topics.messages import Clock as ClockMsg


def test_play_publishes_log_time_and_no_clock_turns_it_off(hub, tmp_path: Path) -> None:
    bus, ep = hub
    log = synthetic_log(tmp_path / "a.mcap", seconds=1.5, hz=50)
    got: list[ClockMsg] = []
    module_clock = Clock()
    seen_log_time: list[int] = []

    def on(sample) -> None:
        msg = codec.decode(ClockMsg, sample.payload.to_bytes())
        got.append(msg)
        module_clock.on_clock(msg)  # what every module's runtime does with it
        seen_log_time.append(module_clock.now_ns())

    sub = bus.session.declare_subscriber("dex/clock", on)
    r = dexlaunch("play", str(log), "--connect", ep, "--rate", "2", "--delay", "0.3")
    assert r.returncode == 0, r.stderr
    n = len(got)
    assert n >= 30  # 100 Hz for about 0.75 s of wall time
    stamps = [m.stamp for m in got]
    assert stamps == sorted(stamps)
    assert T0 <= stamps[0] < T0 + 300_000_000 and stamps[-1] >= T0 + 1_200_000_000
    assert all(m.rate == 2.0 and not m.paused for m in got)
    assert all(T0 <= t <= T0 + 2 * 10**9 for t in seen_log_time)  # modules see log time
    r = dexlaunch("play", str(log), "--connect", ep, "--rate", "4", "--delay", "0.3",
                  "--no-clock")
    assert r.returncode == 0 and len(got) == n
    sub.undeclare()
