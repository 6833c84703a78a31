"""The launcher's own terminal output, written from a thread of its own.

The launcher supervises from one event loop, so it must never wait on its stdout: a slow
reader (`| less`, a paused terminal, a full pipe) blocked every write, and with it the
watchdogs, which then killed healthy modules; a closed one (`| head`) raised BrokenPipeError
out of the loop and left the launcher hanging with its modules unsupervised. Lines go into a
bounded queue instead; a thread writes them with os.write (no Python buffer lock, so a write
blocked at exit cannot hang the interpreter). When the queue is full, lines are dropped and a
count says so; once the output is closed, everything is dropped. The modules' own output is
complete in their log files either way.
"""

from __future__ import annotations

import collections
import os
import threading
from typing import TextIO

MAX_QUEUED = 10_000  # lines; about a minute of a chatty module at 100 lines/s


class LineWriter:
    """`write(text)` never blocks; text reaches `out` in order, unless it had to be dropped."""

    def __init__(self, out: TextIO, max_queued: int = MAX_QUEUED) -> None:
        self.out = out
        try:
            self._fd: int | None = out.fileno()
        except (AttributeError, OSError, ValueError):  # a StringIO in tests: write it directly
            self._fd = None
        self.max_queued = max_queued
        self.dropped = 0  # lines dropped since the last note about it
        self.closed = False  # the reader went away (EPIPE): nothing more is written
        self._q: collections.deque[str] = collections.deque()
        self._cv = threading.Condition()
        self._ending = False
        self._thread = threading.Thread(target=self._run, name="dexlaunch-out", daemon=True)
        self._thread.start()

    def write(self, text: str) -> None:
        with self._cv:
            if self.closed:
                return
            if len(self._q) >= self.max_queued:
                self.dropped += 1
                return
            self._q.append(text)
            self._cv.notify()

    def flush(self) -> None:
        """Nothing to do: the thread writes as soon as it can (TextIO's interface)."""

    def close(self, timeout_s: float = 2.0) -> None:
        """Write out what is queued, waiting at most `timeout_s` for a slow reader."""
        with self._cv:
            self._ending = True
            self._cv.notify()
        self._thread.join(timeout_s)

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._q and not self._ending:
                    self._cv.wait()
                if not self._q:
                    return
                lines, dropped = list(self._q), self.dropped
                self._q.clear()
                self.dropped = 0
            text = "".join(lines)
            if dropped:
                text = (f"[dexlaunch: {dropped} lines not shown: the output was read too slowly; "
                        "every module's output is in its log file]\n") + text
            try:
                self._put(text)
            except (OSError, ValueError):  # EPIPE, EIO, a closed stream: stop writing
                with self._cv:
                    self.closed = True
                    self._q.clear()
                return

    def _put(self, text: str) -> None:
        if self._fd is None:
            self.out.write(text)
            self.out.flush()
            return
        data = memoryview(text.encode(errors="replace"))
        while data:
            n = os.write(self._fd, data)
            data = data[n:]
