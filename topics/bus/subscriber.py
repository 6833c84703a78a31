"""Typed subscriber usable from asyncio as an async iterator.

Zenoh callbacks run on Zenoh's threads (notes/zenoh.md "Handlers and asyncio"). The callback
decodes and appends to a bounded deque that drops the oldest message and counts the drop; it
wakes the event loop only when the consumer is waiting, so a busy consumer costs no
`call_soon_threadsafe` per message.
"""

from __future__ import annotations

import asyncio
import collections
import threading
import time
from collections.abc import AsyncIterator, Callable
from typing import Generic, TypeVar

import zenoh

from topics.bus.stats import STATS
from topics.bus.wire import decode_sample
from topics.codec import DecodeError
from topics.messages import Message

M = TypeVar("M", bound=Message)


def declare_decoding(
    session: zenoh.Session, key: str, model: type[M], deliver: Callable[[str, M], None]
) -> zenoh.Subscriber:
    """A Zenoh subscriber that hands `deliver(key, msg)` only valid messages.

    Anything that fails to decode or validate is counted on its topic and dropped; no exception
    from the payload ever reaches module code.
    """

    # A key without wildcards is the only key its samples can carry: skip building it per sample.
    fixed = key if not any(c in key for c in "*$?#") else None

    def on_sample(sample: zenoh.Sample) -> None:
        k = fixed or str(sample.key_expr)
        try:
            msg = decode_sample(model, sample)
        except DecodeError as exc:
            STATS.malformed(k, exc.reason)
            return
        except Exception as exc:  # noqa: BLE001 - whatever the bytes, never raise into Zenoh
            STATS.malformed(k, f"{type(exc).__name__}: {exc}")
            return
        STATS.received(k)
        deliver(k, msg)

    return session.declare_subscriber(key, on_sample)


class Subscriber(Generic[M]):
    """`async for msg in sub:`; `maxlen=1` keeps only the newest (frames)."""

    def __init__(
        self, session: zenoh.Session, key: str, model: type[M], *, maxlen: int = 1000,
        loop: asyncio.AbstractEventLoop | None = None,
    ) -> None:
        self.key = key
        self.model = model
        self.dropped = 0
        self._q: collections.deque[tuple[str, M]] = collections.deque()
        self._maxlen = maxlen
        self._lock = threading.Lock()
        self._waiter: asyncio.Future[None] | None = None
        self._loop = loop
        self._closed = False
        self._arrived: float | None = None  # time.monotonic() of the newest message
        self._sub = declare_decoding(session, key, model, self._deliver)

    def _deliver(self, key: str, msg: M) -> None:
        now = time.monotonic()
        with self._lock:
            self._arrived = now
            if len(self._q) >= self._maxlen:
                self._q.popleft()
                self.dropped += 1
                STATS.dropped(key)
            self._q.append((key, msg))
            waiter = self._waiter
        if waiter is not None and self._loop is not None:
            self._loop.call_soon_threadsafe(_wake, waiter)

    @property
    def age(self) -> float | None:
        """Seconds since the newest message arrived here, or None if none ever did."""
        arrived = self._arrived
        return None if arrived is None else time.monotonic() - arrived

    @property
    def closed(self) -> bool:
        return self._closed

    def try_next(self) -> M | None:
        with self._lock:
            return self._q.popleft()[1] if self._q else None

    async def next_with_key(self, timeout: float | None = None) -> tuple[str, M] | None:
        """The next (key, message), or None after `timeout` seconds or once closed (`closed`
        tells which)."""
        loop = self._loop
        if loop is None:
            loop = self._loop = asyncio.get_running_loop()
        deadline = None if timeout is None else loop.time() + timeout
        waited = False
        while True:
            with self._lock:
                got = self._q.popleft() if self._q else None
                if got is None:
                    if self._closed:
                        return None
                    if deadline is not None and loop.time() >= deadline:
                        return None
                    fut = loop.create_future()
                    self._waiter = fut
            if got is not None:
                if not waited:
                    # Already queued, so this call has not awaited: yield once, or a backlog (a
                    # slow handler, a starved CPU) runs its handler back to back and starves the
                    # loop's other tasks, the 1 Hz heartbeat among them, until the watchdog
                    # kills the module. (After a wait the loop has run them already.)
                    await asyncio.sleep(0)
                return got
            # The timeout wakes the same future a message does. Not asyncio.wait_for: on 3.11 it
            # swallows a cancellation that comes with a message in the same loop iteration, and
            # the module's shutdown then waits for ever on a task that will not end.
            timer = loop.call_at(deadline, _wake, fut) if deadline is not None else None
            try:
                await fut
            finally:
                if timer is not None:
                    timer.cancel()
                with self._lock:
                    self._waiter = None
            waited = True

    async def next(self, timeout: float | None = None) -> M | None:
        got = await self.next_with_key(timeout)
        return None if got is None else got[1]

    def __aiter__(self) -> AsyncIterator[M]:
        return self._iterate()

    async def _iterate(self) -> AsyncIterator[M]:
        while True:
            msg = await self.next()
            if msg is None:
                return
            yield msg

    def close(self) -> None:
        with self._lock:
            self._closed = True
            waiter = self._waiter
        if waiter is not None and self._loop is not None:
            self._loop.call_soon_threadsafe(_wake, waiter)
        self._sub.undeclare()


def _wake(fut: asyncio.Future[None]) -> None:
    if not fut.done():
        fut.set_result(None)
