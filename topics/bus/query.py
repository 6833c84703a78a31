"""Query/reply over Zenoh queryables, with a timeout (DESIGN.md "topics/": query/reply)."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import TypeVar

import zenoh

from topics import codec
from topics.bus.stats import STATS
from topics.messages import Message

Q = TypeVar("Q", bound=Message)
R = TypeVar("R", bound=Message)


class QueryFailed(RuntimeError):
    pass


def declare_queryable(
    session: zenoh.Session, key: str, request: type[Q], handler: Callable[[Q], Message]
) -> zenoh.Queryable:
    """Answer queries on `key` with `handler(request) -> reply`; runs on a Zenoh thread.

    A malformed request gets an error reply naming the reason, and is counted.
    """

    def on_query(query: zenoh.Query) -> None:
        try:
            if query.payload is None:
                raise codec.DecodeError("query has no payload")
            req = codec.decode(request, query.payload.to_bytes())
        except codec.DecodeError as exc:
            STATS.malformed(key, exc.reason)
            query.reply_err(exc.reason)
            return
        try:
            reply = handler(req)
        except Exception as exc:  # noqa: BLE001 - report the failure to the asker
            query.reply_err(f"{type(exc).__name__}: {exc}")
            return
        query.reply(key, codec.encode(reply))

    return session.declare_queryable(key, on_query)


def query(
    session: zenoh.Session, key: str, request: Message, reply: type[R], timeout: float
) -> R | None:
    """One reply, or None when nobody answered within `timeout` s. Blocking.

    Raises QueryFailed when the replier reported an error or sent a bad reply.
    """
    replies = session.get(key, payload=codec.encode(request), timeout=timeout)
    for r in replies:
        if r.ok is not None:
            try:
                return codec.decode(reply, r.ok.payload.to_bytes())
            except codec.DecodeError as exc:
                raise QueryFailed(f"bad reply on {key}: {exc.reason}") from exc
        if r.err is not None:
            raise QueryFailed(f"{key} replied with an error: {r.err.payload.to_string()}")
    return None


async def query_async(
    session: zenoh.Session, key: str, request: Message, reply: type[R], timeout: float
) -> R | None:
    return await asyncio.to_thread(query, session, key, request, reply, timeout)
