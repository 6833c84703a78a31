"""The clock modules read: wall time live, log time once playback publishes `dex/clock`.

Between clock messages, log time advances from the last one at its rate (or stands still when
paused), so a module stepping at 10 Hz sees smooth log time. Live, `now_ns()` is
`time.time_ns()`.
"""

from __future__ import annotations

import threading
import time

from topics.messages import Clock as ClockMsg

#: With no clock message for this long, playback is over and wall time returns.
LOG_CLOCK_TIMEOUT_S = 2.0


class Clock:
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._log_ns: int | None = None
        self._mono_at = 0.0
        self._rate = 1.0
        self._paused = False

    def on_clock(self, msg: ClockMsg) -> None:
        """Feed a `dex/clock` message (thread-safe; called from a Zenoh thread)."""
        with self._lock:
            self._log_ns = msg.stamp
            self._mono_at = time.monotonic()
            self._rate = msg.rate
            self._paused = msg.paused

    @property
    def is_log_time(self) -> bool:
        with self._lock:
            return self._log_ns is not None and time.monotonic() - self._mono_at < LOG_CLOCK_TIMEOUT_S

    def now_ns(self) -> int:
        with self._lock:
            if self._log_ns is None:
                return time.time_ns()
            elapsed = time.monotonic() - self._mono_at
            if elapsed >= LOG_CLOCK_TIMEOUT_S:
                return time.time_ns()
            if self._paused:
                return self._log_ns
            return self._log_ns + int(elapsed * self._rate * 1e9)


class ManualClock(Clock):
    """A clock the caller sets: deterministic replay and tests."""

    def __init__(self, start_ns: int = 0) -> None:
        super().__init__()
        self.t = start_ns

    def now_ns(self) -> int:
        return self.t

    def set(self, t_ns: int) -> None:
        self.t = t_ns
