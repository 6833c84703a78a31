"""Per-topic counters shared by the readers of one process: drops, malformed payloads, rates.

A bad payload is counted and logged at most once per second per topic (bus issue, "Bad input").
"""

from __future__ import annotations

import logging
import threading
import time
from collections import defaultdict
from dataclasses import dataclass, field

log = logging.getLogger("topics.bus")


@dataclass
class TopicCounters:
    received: int = 0
    dropped: int = 0
    malformed: int = 0
    last_reason: str = ""
    _last_log: float = field(default=0.0, repr=False)


class BusStats:
    """Thread-safe: Zenoh callbacks run on Zenoh's threads."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.topics: dict[str, TopicCounters] = defaultdict(TopicCounters)
        self.published: dict[str, int] = defaultdict(int)

    def received(self, key: str) -> None:
        with self._lock:
            self.topics[key].received += 1

    def dropped(self, key: str, n: int = 1) -> None:
        with self._lock:
            self.topics[key].dropped += n

    def malformed(self, key: str, reason: str) -> None:
        now = time.monotonic()
        with self._lock:
            c = self.topics[key]
            c.malformed += 1
            c.last_reason = reason
            should_log = now - c._last_log >= 1.0
            if should_log:
                c._last_log = now
                count = c.malformed
        if should_log:
            log.warning("dropped malformed payload on %s (%d so far): %s", key, count, reason)

    def sent(self, key: str) -> None:
        with self._lock:
            self.published[key] += 1

    def snapshot(self) -> tuple[dict[str, int], dict[str, int], dict[str, int]]:
        """(received, dropped, malformed) per topic, for the module status."""
        with self._lock:
            rec = {k: c.received for k, c in self.topics.items()}
            drop = {k: c.dropped for k, c in self.topics.items() if c.dropped}
            bad = {k: c.malformed for k, c in self.topics.items() if c.malformed}
        return rec, drop, bad


#: The process-wide counters; modules report them in their status.
STATS = BusStats()
