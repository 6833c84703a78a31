"""Latest-value reader: DEXTER's datasocket read (thesis 8.2.1).

`get()` returns the newest value, or None when it is older than the input's timeout, so a
dropped sensor costs only its own data. Age is measured from when the value arrived here.
"""

from __future__ import annotations

import threading
import time
from typing import Generic, TypeVar

import zenoh

from topics.bus.subscriber import declare_decoding
from topics.messages import Message

M = TypeVar("M", bound=Message)


class LatestReader(Generic[M]):
    def __init__(self, session: zenoh.Session, key: str, model: type[M], timeout: float) -> None:
        if timeout <= 0:
            raise ValueError(f"read timeout of {key} must be > 0 s, not {timeout}")
        self.key = key
        self.model = model
        self.timeout = timeout
        self.timeouts = 0  # reads that found no value, or only a stale one
        self.updates = 0
        self._value: M | None = None
        self._arrived = 0.0
        self._lock = threading.Lock()
        self._sub = declare_decoding(session, key, model, self._deliver)

    def _deliver(self, _key: str, msg: M) -> None:
        with self._lock:
            self._value = msg
            self._arrived = time.monotonic()
            self.updates += 1

    @property
    def age(self) -> float | None:
        """Seconds since the newest value arrived, or None if none ever did."""
        with self._lock:
            return None if self._value is None else time.monotonic() - self._arrived

    @property
    def stale(self) -> bool:
        age = self.age
        return age is None or age > self.timeout

    def get(self) -> M | None:
        with self._lock:
            value, arrived = self._value, self._arrived
        if value is None or time.monotonic() - arrived > self.timeout:
            self.timeouts += 1
            return None
        return value

    def close(self) -> None:
        self._sub.undeclare()
