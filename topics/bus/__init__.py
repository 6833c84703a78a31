"""The typed bus over Zenoh (DESIGN.md "Bus semantics").

    bus = Bus(BusConfig(listen=["tcp/127.0.0.1:7447"]))
    pub = bus.publisher("dex/vehicle/state")            # model comes from the registry
    state = bus.latest("dex/vehicle/state")             # datasocket read with the registry timeout
    async for report in bus.subscriber("dex/detect/*/lines"): ...
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import zenoh

from topics import registry
from topics.bus.config import ENV_BUS, BusConfig, open_session
from topics.bus.latest import LatestReader
from topics.bus.publisher import Publisher
from topics.bus.query import QueryFailed, declare_queryable, query, query_async
from topics.bus.stats import STATS, BusStats
from topics.bus.subscriber import Subscriber
from topics.messages import Message

__all__ = [
    "ENV_BUS", "STATS", "Bus", "BusConfig", "BusStats", "LatestReader", "Publisher",
    "QueryFailed", "Subscriber", "open_session",
]


class Bus:
    """One Zenoh session and the typed endpoints declared on it."""

    def __init__(self, config: BusConfig | None = None, session: zenoh.Session | None = None):
        self.config = config or BusConfig.from_env()
        self.session = session or open_session(self.config)
        self._owned: list[Any] = []

    @staticmethod
    def model_of(key: str, model: type[Message] | None) -> type[Message]:
        return model or registry.lookup(key).model

    def publisher(self, key: str, model: type[Message] | None = None) -> Publisher:
        pub = Publisher(self.session, key, self.model_of(key, model), shm=self.config.shm)
        self._owned.append(pub)
        return pub

    def subscriber(
        self, key: str, model: type[Message] | None = None, maxlen: int | None = None
    ) -> Subscriber[Any]:
        if maxlen is None:
            maxlen = 1 if _spec_flag(key, "latest_only") else 1000
        sub = Subscriber(self.session, key, self.model_of(key, model), maxlen=maxlen)
        self._owned.append(sub)
        return sub

    def latest(
        self, key: str, timeout: float | None = None, model: type[Message] | None = None
    ) -> LatestReader[Any]:
        if timeout is None:
            timeout = registry.lookup(key).timeout_s
        reader = LatestReader(self.session, key, self.model_of(key, model), timeout)
        self._owned.append(reader)
        return reader

    def queryable(
        self, key: str, request: type[Message], handler: Callable[[Any], Message]
    ) -> zenoh.Queryable:
        q = declare_queryable(self.session, key, request, handler)
        self._owned.append(q)
        return q

    def query(self, key: str, request: Message, reply: type[Message], timeout: float) -> Any:
        return query(self.session, key, request, reply, timeout)

    async def query_async(
        self, key: str, request: Message, reply: type[Message], timeout: float
    ) -> Any:
        return await query_async(self.session, key, request, reply, timeout)

    def token(self, key: str) -> zenoh.LivelinessToken:
        tok = self.session.liveliness().declare_token(key)
        self._owned.append(tok)
        return tok

    def close(self) -> None:
        for obj in reversed(self._owned):
            try:
                obj.close() if hasattr(obj, "close") else obj.undeclare()
            except Exception:  # noqa: BLE001 - closing; the session goes next anyway
                pass
        self._owned.clear()
        if not self.session.is_closed():
            self.session.close()

    def __enter__(self) -> Bus:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def _spec_flag(key: str, flag: str) -> bool:
    try:
        return bool(getattr(registry.lookup(key), flag))
    except registry.UnknownTopic:
        return False
