"""Subscriber.next(timeout) on a real Zenoh session: timeouts, close, and cancellation."""

from __future__ import annotations

import asyncio

import pytest

from topics.bus import Bus, BusConfig
from topics.messages import LineReport

KEY = "dex/detect/waiter/lines"


@pytest.fixture
def bus():
    b = Bus(BusConfig(listen=["tcp/127.0.0.1:0"]))
    yield b
    b.close()


def report(n: int) -> LineReport:
    return LineReport(stamp=n, source="test", fits=[])


def test_a_cancel_that_comes_with_a_message_still_cancels(bus: Bus) -> None:
    """The message's wake-up and the cancel land in one loop iteration (a module shutting down
    while its input streams). With asyncio.wait_for the cancel was swallowed on Python 3.11, the
    handler task went on, and the module's shutdown hung until its watchdog killed it."""
    sub = bus.subscriber(KEY, LineReport)

    async def main() -> None:
        task = asyncio.ensure_future(sub.next(5.0))
        await asyncio.sleep(0.05)  # the task now waits
        sub._deliver(KEY, report(1))  # as Zenoh's thread would: schedules the wake-up
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await asyncio.wait_for(task, 2.0)

    asyncio.run(main())


def test_next_times_out_then_delivers_then_ends_on_close(bus: Bus) -> None:
    sub = bus.subscriber(KEY, LineReport)
    pub = bus.publisher(KEY)

    async def main() -> None:
        loop = asyncio.get_running_loop()
        t0 = loop.time()
        assert await sub.next(0.2) is None and not sub.closed
        assert 0.15 <= loop.time() - t0 < 2.0
        assert sub.age is None
        deadline = loop.time() + 10
        got = None
        while got is None and loop.time() < deadline:  # until the route is up
            pub.put(report(7))
            got = await sub.next(0.2)
        assert got is not None and got.stamp == 7
        assert sub.age is not None and sub.age < 5
        loop.call_later(0.1, sub.close)
        assert await sub.next(5.0) is None and sub.closed

    asyncio.run(main())
