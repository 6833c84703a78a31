"""Playback with the original relative timing, pause, seek, rate and step (thesis 5.1).

The player owns log time: `position()` is the current log time, which the clock thread publishes
on `dex/clock` so modules run on it (topics/clock.py). Each message is sent when the wall clock
reaches its place on the timeline `wall = anchor_wall + (log_time - anchor_log) / rate`; a
pause, seek or rate change re-anchors the timeline. Seeking asks the reader for messages from
the new time, which reads only the chunks the index points at.
"""

from __future__ import annotations

import math
import queue
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from logs.keys import Act, Action
from logs.reader import LogReader, Record, merged

RATES = (0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
#: The last 0.5 ms before a message are waited by a busy loop: a timed wait (or a yield) can
#: wake a scheduler time slice late on a loaded machine. It costs at most 0.5 ms per message.
_SPIN_S = 0.0005


@dataclass
class PlayOptions:
    rate: float = 1.0
    start_s: float = 0.0  # from the log start
    end_s: float | None = None
    loop: bool = False
    paused: bool = False


class Player:
    def __init__(self, readers: list[LogReader], send: Callable[[Any], None],
                 keep: Callable[[str], bool] | None, options: PlayOptions,
                 prepare: Callable[[Record], Any] = lambda rec: rec) -> None:
        """`prepare(rec)` runs before the message is due (splitting a frame takes a while),
        `send(prepared)` when it is due."""
        self.readers = readers
        self.send = send
        self.prepare = prepare
        self.keep = keep
        self.opts = options
        if not (math.isfinite(options.rate) and options.rate > 0):
            raise ValueError(f"rate {options.rate!r} is not a finite number > 0")
        # A file with no message has no start time; it must not pull the timeline to 0.
        timed = [r for r in readers if r.contents.chunks]
        if not timed:
            raise ValueError("no messages in " + ", ".join(r.path for r in readers))
        self.t0 = min(r.start_time for r in timed)
        t_last = max(r.end_time for r in timed)
        self.t_end = t_last + 1 if options.end_s is None else min(
            t_last + 1, self.t0 + int(options.end_s * 1e9))
        self.rate = options.rate
        self.paused = options.paused
        self.sent = 0
        self.finished = False
        self.started = False  # log time stands at the start until run() begins
        self.commands: queue.SimpleQueue[Action] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self.start_ns = self.t0 + int(options.start_s * 1e9)  # where playback (and a loop) starts
        self._anchor_log = self.start_ns
        self._anchor_wall = time.monotonic()
        self._it: Iterator[Record] = iter(())
        self._next: Record | None = None
        self._ready: tuple[Record, Any] | None = None  # the next message, prepared

    # ---- time ---------------------------------------------------------------------------------
    def position(self) -> int:
        """Current log time (ns); thread-safe."""
        with self._lock:
            if self.paused or self.finished or not self.started:
                return self._anchor_log
            t = self._anchor_log + int((time.monotonic() - self._anchor_wall) * self.rate * 1e9)
            return min(t, self.t_end)

    @property
    def duration_ns(self) -> int:
        return max(0, self.t_end - 1 - self.t0)

    def _reanchor(self, log_ns: int) -> None:
        with self._lock:
            self._anchor_log = log_ns
            self._anchor_wall = time.monotonic()

    def _seek(self, log_ns: int) -> None:
        log_ns = max(self.t0, min(log_ns, self.t_end - 1))
        self._it = merged(self.readers, log_ns, self.t_end, self.keep)
        self._next = next(self._it, None)
        self._reanchor(log_ns)

    # ---- commands -----------------------------------------------------------------------------
    def apply(self, a: Action) -> bool:
        """Apply one action; False when it asks to quit."""
        if a.act == Act.QUIT:
            return False
        pos = self.position()
        if a.act == Act.TOGGLE_PAUSE:
            with self._lock:
                self.paused = not self.paused
            self._reanchor(pos)
        elif a.act == Act.SEEK:
            self._seek(pos + int(a.value * 1e9))
        elif a.act == Act.JUMP:
            self._seek(self.t0 + int(a.value * 1e9))
        elif a.act in (Act.FASTER, Act.SLOWER):
            i = min(range(len(RATES)), key=lambda k: abs(RATES[k] - self.rate))
            i = min(i + 1, len(RATES) - 1) if a.act == Act.FASTER else max(i - 1, 0)
            self.rate = RATES[i]
            self._reanchor(pos)
        elif a.act == Act.STEP:
            with self._lock:
                self.paused = True
            if self._next is not None:
                rec = self._next
                self._emit(rec)
                self._next = next(self._it, None)
                self._reanchor(rec.log_time)
        return True

    def _emit(self, rec: Record) -> None:
        ready = self._ready
        self.send(ready[1] if ready is not None and ready[0] is rec else self.prepare(rec))
        self._ready = None
        self.sent += 1

    # ---- loop ---------------------------------------------------------------------------------
    def _wait(self, stop: threading.Event, until_wall: float | None) -> Action | None:
        """Sleep until `until_wall` (monotonic) or a command; None means the time came."""
        while not stop.is_set():
            now = time.monotonic()
            left = 0.05 if until_wall is None else until_wall - now
            if left <= 0:
                return None
            if left <= _SPIN_S:
                while time.monotonic() < until_wall:  # type: ignore[operator]
                    pass
                return None
            try:
                return self.commands.get(timeout=min(left - _SPIN_S, 0.05))
            except queue.Empty:
                if until_wall is None:
                    return None
        return Action(Act.QUIT)

    def run(self, stop: threading.Event) -> None:
        """Play until the end (or for ever with loop), a quit action, or `stop`."""
        self._seek(self._anchor_log)
        with self._lock:
            self.started = True
        while not stop.is_set():
            rec = self._next
            if rec is None:
                if self.opts.loop:
                    self._seek(self.start_ns)  # back to --start, not to the log's start
                    if self._next is not None:
                        continue
                    break  # nothing to play at all: looping would spin
                if self.paused:  # at the end, but a seek back may still come
                    a = self._wait(stop, None)
                    if a is not None and not self.apply(a):
                        break
                    continue
                break
            if self._ready is None or self._ready[0] is not rec:
                self._ready = (rec, self.prepare(rec))
            if self.paused:
                due = None
            else:
                with self._lock:
                    due = self._anchor_wall + (rec.log_time - self._anchor_log) / 1e9 / self.rate
            a = self._wait(stop, due)
            if a is not None:
                if not self.apply(a):
                    break
                continue
            if self.paused:
                continue
            self._emit(rec)
            self._next = next(self._it, None)
        end = self.position()
        with self._lock:
            self._anchor_log = end  # the bar and the clock stay where playback ended
            self.finished = True
