"""Pure timing cores: drift-free release times, rate decimation, sequence gaps, late reads,
and frame numbers from driver timestamps.

No clock is read here; callers pass `now_ns`. A schedule is absolute (frame k is due at
start + offset_k), so waiting errors never accumulate the way repeated sleep(period) does.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Release:
    due_ns: int  # when the frame is due (its capture time)
    wait_ns: int  # how long to wait from now; 0 when due already
    late: bool  # due so long ago that the schedule was moved forward


class Pacer:
    """Release times for frames at offsets from a start time (a recording's timing).

    When the caller falls more than `late_ns` behind, the schedule moves forward so the frame
    is due now: a slow reader gets frames late but never in a burst, like a camera's ring buffer.
    """

    def __init__(self, late_ns: int) -> None:
        self.late_ns = late_ns
        self.start_ns: int | None = None
        self.late_count = 0

    def release(self, offset_ns: int, now_ns: int) -> Release:
        if self.start_ns is None:
            self.start_ns = now_ns - offset_ns
        due = self.start_ns + offset_ns
        if now_ns - due > self.late_ns:
            self.start_ns += now_ns - due
            self.late_count += 1
            return Release(due_ns=now_ns, wait_ns=0, late=True)
        return Release(due_ns=due, wait_ns=max(0, due - now_ns), late=False)

    def restart(self) -> None:
        self.start_ns = None


class Decimator:
    """Keeps frames at most `rate` per second on an absolute grid of slots.

    A frame is kept when its stamp reaches the next slot (less a quarter period of jitter); the
    next slot is then the first grid slot after the stamp, so the kept rate does not drift.
    """

    def __init__(self, period_ns: int) -> None:
        if period_ns <= 0:
            raise ValueError(f"period must be positive, got {period_ns} ns")
        self.period_ns = period_ns
        self.origin_ns: int | None = None
        self.next_slot = 0
        self.skipped = 0

    def keep(self, stamp_ns: int) -> bool:
        if self.origin_ns is None:
            self.origin_ns = stamp_ns
        slot = (stamp_ns - self.origin_ns + self.period_ns // 4) // self.period_ns
        if slot < self.next_slot:
            self.skipped += 1
            return False
        self.next_slot = slot + 1
        return True


class SequenceGaps:
    """Counts frames the device dropped, from gaps in its sequence numbers.

    A sequence that goes backwards (device reset, reconnect, looped file) starts a new run
    without counting anything.
    """

    def __init__(self) -> None:
        self.last: int | None = None
        self.dropped = 0

    def feed(self, sequence: int) -> int:
        """Frames missing before this one (0 when none)."""
        gap = 0
        if self.last is not None and sequence > self.last + 1:
            gap = sequence - self.last - 1
            self.dropped += gap
        self.last = sequence
        return gap

    def reset(self) -> None:
        self.last = None


class LateReads:
    """Counts reads that came more than half a period after their slot on an absolute grid.

    Frames the device dropped (`skipped`) move the slot on without counting as late. A late
    frame restarts the grid at itself, so one stall (or a shift of phase) counts once.
    """

    def __init__(self, period_ns: int) -> None:
        self.period_ns = period_ns
        self.next_ns: int | None = None
        self.late = 0

    def feed(self, arrival_ns: int, skipped: int = 0) -> bool:
        if self.period_ns <= 0:
            return False
        if self.next_ns is None:
            self.next_ns = arrival_ns + self.period_ns
            return False
        due = self.next_ns + skipped * self.period_ns
        is_late = arrival_ns - due > self.period_ns // 2
        self.next_ns = (arrival_ns if is_late else due) + self.period_ns
        self.late += is_late
        return is_late

    def reset(self) -> None:
        self.next_ns = None


class StampSequencer:
    """Numbers frames from their driver timestamps, counting missing periods as drops.

    A gap of 2.4 periods between two buffers means one frame between them was dropped; a gap
    under 1.5 periods means none. Without a known period every frame is simply the next one.
    """

    def __init__(self, period_ns: int) -> None:
        self.period_ns = period_ns
        self.last_ns: int | None = None
        self.sequence = -1

    def feed(self, stamp_ns: int) -> tuple[int, int]:
        """(sequence number, frames dropped just before this one)."""
        gap = 0
        if self.last_ns is not None and self.period_ns > 0:
            steps = round((stamp_ns - self.last_ns) / self.period_ns)
            gap = max(0, steps - 1)
        self.sequence += 1 + gap
        self.last_ns = stamp_ns
        return self.sequence, gap
