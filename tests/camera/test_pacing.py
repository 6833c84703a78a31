"""Pure timing cores: absolute release schedule, decimation, sequence gaps, late reads."""

from __future__ import annotations

import pytest

from hal.camera.files.timeline import Timeline
from hal.camera.files.timestamps import StampRow
from hal.camera.pacing import Decimator, LateReads, Pacer, SequenceGaps

MS = 1_000_000
P15 = round(1e9 / 15)


def test_pacer_waits_to_an_absolute_schedule() -> None:
    pacer = Pacer(late_ns=P15)
    assert pacer.release(0, 1000 * MS).wait_ns == 0
    # Frame 1 due 66.7 ms after frame 0, whenever the caller asks.
    r = pacer.release(P15, 1010 * MS)
    assert r.due_ns == 1000 * MS + P15 and r.wait_ns == 1000 * MS + P15 - 1010 * MS
    # A caller that overslept a little does not shift later frames (no drift).
    r2 = pacer.release(2 * P15, 1000 * MS + 2 * P15 + 5 * MS)
    assert r2.due_ns == 1000 * MS + 2 * P15 and r2.wait_ns == 0 and not r2.late


def test_pacer_moves_forward_after_a_stall_instead_of_bursting() -> None:
    pacer = Pacer(late_ns=P15)
    pacer.release(0, 0)
    r = pacer.release(P15, 500 * MS)  # 433 ms late
    assert r.late and r.due_ns == 500 * MS and pacer.late_count == 1
    nxt = pacer.release(2 * P15, 500 * MS)
    assert nxt.wait_ns == P15 and not nxt.late  # one period after the late frame


def test_decimator_keeps_rate_on_a_grid() -> None:
    d = Decimator(period_ns=100 * MS)  # 10 Hz out of a 30 Hz camera
    stamps = [round(i * 1e9 / 30) for i in range(300)]
    kept = [s for s in stamps if d.keep(s)]
    assert len(kept) == 100 and d.skipped == 200
    gaps = {b - a for a, b in zip(kept, kept[1:], strict=False)}
    assert max(gaps) - min(gaps) <= 1  # every 3rd frame, no drift
    with pytest.raises(ValueError):
        Decimator(0)


def test_decimator_keeps_everything_at_the_same_rate_with_jitter() -> None:
    d = Decimator(period_ns=P15)
    jitter = [0, 9, -7, 12, -12, 3, 0, -9]
    assert all(d.keep(i * P15 + j * MS) for i, j in enumerate(jitter))


def test_sequence_gaps_count_drops_and_ignore_resets() -> None:
    g = SequenceGaps()
    assert [g.feed(s) for s in (5, 6, 9, 10)] == [0, 0, 2, 0]
    assert g.feed(0) == 0 and g.dropped == 2  # went back: a new run
    g.reset()
    assert g.feed(100) == 0


def test_late_reads_count_once_per_stall_and_not_for_drops() -> None:
    lr = LateReads(P15)
    t = 0
    assert not lr.feed(t)
    for _ in range(5):
        t += P15
        assert not lr.feed(t + 3 * MS)
    t += 3 * P15  # two frames dropped by the device: on time for its slot
    assert not lr.feed(t, skipped=2)
    assert lr.feed(t + P15 + P15 * 3 // 4)  # this one came 0.75 period late
    assert not lr.feed(t + 2 * P15 + P15 * 3 // 4)  # the grid moved with it
    assert lr.late == 1


def test_timeline_even_spacing_and_loops() -> None:
    tl = Timeline(3, fps=15)
    assert [tl.offset_ns(k) for k in range(4)] == [0, P15, round(2e9 / 15), round(3e9 / 15)]
    assert [tl.sequence(k) for k in range(5)] == [0, 1, 2, 3, 4]
    assert [tl.index(k) for k in range(5)] == [0, 1, 2, 0, 1]
    assert tl.offset_ns(15 * 1000) == 1000 * 10**9  # exact after 1000 s: no rounding drift


def test_timeline_replays_recorded_intervals_and_numbers() -> None:
    rows = [StampRow(10, 1_000 * MS), StampRow(11, 1_050 * MS), StampRow(14, 1_250 * MS)]
    tl = Timeline(3, rows=rows)
    assert [tl.offset_ns(k) for k in range(3)] == [0, 50 * MS, 250 * MS]
    assert tl.period_ns == 125 * MS
    # The loop restarts one mean period after the last frame; numbers keep rising.
    assert tl.offset_ns(3) == 375 * MS and tl.sequence(3) == 15 and tl.sequence(5) == 19
    assert tl.recorded_stamp_ns(1) == 1_050 * MS
    # fps= overrides the recorded timing but keeps the recorded numbers.
    even = Timeline(3, fps=10, rows=rows)
    assert even.offset_ns(2) == 200 * MS and even.sequence(2) == 14
    with pytest.raises(ValueError, match="2 timestamp rows for 3"):
        Timeline(3, rows=rows[:2])
