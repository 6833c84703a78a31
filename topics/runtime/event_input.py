"""A handler's input (`Module.on`) with a read timeout, like a latest-value input (thesis 8.2.1).

The handler's wait for its next message times out after the input's timeout; each timeout is
counted, and while no message has arrived for longer than that the input is stale. So a dead
camera shows in its detector's status (`stale_inputs`, `timeouts`, DEGRADED unless optional)
exactly as a dead sensor behind `Module.input` does.
"""

from __future__ import annotations

from typing import Any

from topics.bus.subscriber import Subscriber


class EventInput:
    """`key`, `timeout`, `stale` and `timeouts`: what the module's status reads of an input."""

    def __init__(self, key: str, timeout: float, sub: Subscriber[Any]) -> None:
        if timeout <= 0:
            raise ValueError(f"read timeout of {key} must be > 0 s, not {timeout}")
        self.key = key
        self.timeout = timeout
        self.timeouts = 0  # waits for the next message that timed out
        self._sub = sub

    @property
    def stale(self) -> bool:
        age = self._sub.age
        return age is None or age > self.timeout

    async def next(self) -> Any | None:
        """The next message; None once the subscriber is closed. Counts each timeout."""
        while True:
            msg = await self._sub.next(self.timeout)
            if msg is not None or self._sub.closed:
                return msg
            self.timeouts += 1
