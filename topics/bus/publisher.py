"""Typed publisher: one topic, one message model."""

from __future__ import annotations

import time
from typing import Any

import zenoh

from topics.bus.stats import STATS
from topics.bus.wire import Encoder
from topics.messages import Message


def zenoh_options() -> dict[str, Any]:
    """Options of the zenoh.Publisher under every typed publisher (bench/transport.py declares
    its raw-Zenoh baseline with the same ones, so that ratio measures only this layer).

    Never drop silently: block on congestion (notes/zenoh.md: zenoh lost nothing with blocking
    congestion control). Slow readers cannot stall us, because our subscriber callbacks never
    block: they drop the oldest and count it (topics/bus/subscriber.py).
    """
    return {"congestion_control": zenoh.CongestionControl.BLOCK}


class Publisher:
    def __init__(
        self, session: zenoh.Session, key: str, model: type[Message], *, shm: bool = True
    ) -> None:
        """`shm`: put big arrays in explicit shared memory (topics/bus/wire.py); off when the
        session's shared-memory transport is off."""
        self.key = key
        self.model = model
        self._pub = session.declare_publisher(key, **zenoh_options())
        self._enc = Encoder(shm=shm)
        self.count = 0
        self._rate_t0 = time.monotonic()
        self._rate_n = 0
        self.rate_hz = 0.0

    def put(self, msg: Message) -> None:
        if not isinstance(msg, self.model):
            raise TypeError(f"{self.key} carries {self.model.__name__}, not {type(msg).__name__}")
        self._enc.put(self._pub, msg)
        self.count += 1
        STATS.sent(self.key)

    @property
    def matched(self) -> bool:
        """Whether any subscriber of this key is known to this session yet."""
        return bool(self._pub.matching_status.matching)

    def wait_matched(self, timeout: float) -> bool:
        """Block until a subscriber is known (a new session learns of them a moment after it
        opens; a put before that reaches nobody). False after `timeout` s."""
        deadline = time.monotonic() + timeout
        while not self.matched:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.005)
        return True

    def sample_rate(self) -> float:
        """Messages per second since the last call (the status reports it at 1 Hz)."""
        now = time.monotonic()
        dt = now - self._rate_t0
        if dt > 0:
            self.rate_hz = (self.count - self._rate_n) / dt
        self._rate_t0, self._rate_n = now, self.count
        return self.rate_hz

    def close(self) -> None:
        self._pub.undeclare()
