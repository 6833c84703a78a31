"""Restart policy as a pure core: exits in, decisions out (thesis 5.1, DEXLAUNCH).

never: a module that ends stays down. on-failure: restart after a crash, a signal or a watchdog
kill, not after a clean exit 0. always: restart after any exit. Restarts are counted in a
sliding window; more than `max_restarts` in `window_s` gives up (the module is failed). The delay
before a restart starts at `backoff_s` and doubles with each restart still in the window, up to
`backoff_max_s`.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from dexlaunch.manifest.model import Restart


@dataclass(frozen=True)
class Decision:
    restart: bool
    delay_s: float = 0.0
    failed: bool = False  # gave up: show the module as failed
    reason: str = ""


class RestartTracker:
    def __init__(self, policy: Restart) -> None:
        self.policy = policy
        self._recent: deque[float] = deque()
        self.total = 0

    def on_exit(self, now: float, failed: bool, why: str) -> Decision:
        p = self.policy
        if p.policy == "never" or (p.policy == "on-failure" and not failed):
            return Decision(False, failed=failed, reason=f"{why}; restart policy {p.policy}")
        while self._recent and now - self._recent[0] > p.window_s:
            self._recent.popleft()
        if len(self._recent) >= p.max_restarts:
            return Decision(False, failed=True, reason=f"{why}; gave up after {len(self._recent)} "
                            f"restarts in {p.window_s:g} s")
        delay = min(p.backoff_max_s, p.backoff_s * (2 ** len(self._recent)))
        self._recent.append(now)
        self.total += 1
        return Decision(True, delay_s=delay, reason=f"{why}; restart in {delay:.2f} s")
