"""What a module reports about itself once a second: CPU, memory, rates, stale inputs."""

from __future__ import annotations

import os
import time


class CpuMeter:
    """% of one core used by this process since the last call (from os.times, no psutil)."""

    def __init__(self) -> None:
        t = os.times()
        self._cpu = t.user + t.system
        self._wall = time.monotonic()

    def sample(self) -> float:
        t = os.times()
        cpu, wall = t.user + t.system, time.monotonic()
        dt = wall - self._wall
        pct = 100.0 * (cpu - self._cpu) / dt if dt > 0 else 0.0
        self._cpu, self._wall = cpu, wall
        return pct


def rss_mb() -> float:
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 1e6
    except (OSError, ValueError, IndexError):
        return 0.0
