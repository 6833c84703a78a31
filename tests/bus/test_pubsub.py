"""Publish/subscribe, timeouts, query/reply and malformed floods between two real processes."""

from __future__ import annotations

import asyncio
import time

import pytest

from tests.conftest import wait_until
from topics.bus import STATS, QueryFailed
from topics.messages import LineReport, PhysicalState, RouteLocalization


def test_publish_subscribe_between_processes(hub, peer) -> None:
    bus, ep = hub
    sub = bus.subscriber("dex/detect/peer/lines")
    p = peer("publish", "--connect", ep, "--count", "50", "--rate", "200")
    p.wait_for("ready")
    p.wait_for("done")

    async def collect() -> list[LineReport]:
        got = []
        while True:
            m = await sub.next(timeout=2.0)
            if m is None:
                return got
            got.append(m)

    got = asyncio.run(collect())
    stamps = [m.stamp for m in got]
    # The subscriber may join after the first few puts; what arrives is in order, gap-free.
    assert stamps, "no message crossed between the processes"
    assert stamps == list(range(stamps[0], 51))
    assert got[-1].fits[0].a == pytest.approx(0.05)


def test_latest_reader_times_out_and_recovers(hub, peer) -> None:
    bus, ep = hub
    reader = bus.latest("dex/detect/peer/lines", timeout=0.3)
    p = peer("publish", "--connect", ep, "--rate", "50")
    p.wait_for("ready")
    assert wait_until(lambda: reader.get() is not None, 10.0)
    p.send("pause")
    assert wait_until(lambda: reader.get() is None, 5.0)
    assert reader.age is not None and reader.age > 0.3
    before = reader.timeouts
    assert reader.get() is None and reader.timeouts == before + 1
    p.send("resume")
    assert wait_until(lambda: reader.get() is not None, 5.0)
    assert reader.age is not None and reader.age <= 0.3


def test_query_reply_between_processes(hub, peer) -> None:
    bus, ep = hub
    p = peer("queryable", "--connect", ep)
    p.wait_for("ready")
    req = PhysicalState(stamp=42, latitude=41.5, longitude=-81.6, heading=7.0, speed=3.0)
    reply = None
    deadline = time.monotonic() + 10
    while reply is None and time.monotonic() < deadline:  # the queryable may not be known yet
        reply = bus.query("dex/test/locate", req, RouteLocalization, timeout=1.0)
    assert reply is not None
    assert (reply.stamp, reply.segment_id, reply.distance_along) == (42, 7, 6.0)


def test_query_without_queryable_returns_none(hub) -> None:
    bus, _ = hub
    req = PhysicalState(stamp=1, latitude=0, longitude=0, heading=0)
    assert bus.query("dex/test/nobody", req, RouteLocalization, timeout=0.2) is None


def test_query_with_wrong_reply_model_fails_clearly(hub, peer) -> None:
    bus, ep = hub
    p = peer("queryable", "--connect", ep)
    p.wait_for("ready")
    req = PhysicalState(stamp=1, latitude=0, longitude=0, heading=0)
    with pytest.raises(QueryFailed, match="schema"):
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            bus.query("dex/test/locate", req, LineReport, timeout=1.0)


def test_malformed_flood_is_counted_and_valid_messages_still_arrive(hub, peer) -> None:
    bus, ep = hub
    key = "dex/detect/flood/lines"
    sub = bus.subscriber(key)
    bad_before = STATS.snapshot()[2].get(key, 0)
    p = peer("flood", "--connect", ep, "--key", key, "--count", "200", "--rate", "500")
    p.wait_for("ready")
    p.wait_for("done", timeout=30)

    async def collect() -> list[int]:
        got = []
        while (m := await sub.next(timeout=2.0)) is not None:
            got.append(m.stamp)
        return got

    stamps = asyncio.run(collect())
    assert stamps and stamps == list(range(stamps[0], 201))
    bad = STATS.snapshot()[2].get(key, 0) - bad_before
    # four bad payloads follow every valid one that was seen
    assert bad >= 4 * (len(stamps) - 1)


def test_publisher_knows_when_a_subscriber_is_there(hub, peer) -> None:
    bus, _ep = hub
    pub = bus.publisher("dex/route/plan")
    assert not pub.matched and not pub.wait_matched(0.05)
    sub = bus.subscriber("dex/route/plan")
    assert pub.wait_matched(5.0)
    sub.close()


def test_a_backlog_does_not_starve_the_event_loop(hub, peer) -> None:
    """Messages queued faster than a handler takes them (a starved CPU, a slow step) are
    handed out one loop turn at a time, so the module's other tasks - its heartbeat - still
    run between them (a flooded LIDAR node was killed by its watchdog when they did not)."""
    bus, ep = hub
    sub = bus.subscriber("dex/detect/peer/lines")
    p = peer("publish", "--connect", ep, "--count", "60", "--rate", "2000")
    p.wait_for("ready")
    p.wait_for("done")  # the whole burst is queued before the loop runs

    async def drain() -> list[str]:
        events: list[str] = []
        done = False

        async def other_task() -> None:
            while not done:
                events.append("t")
                await asyncio.sleep(0)

        ticker = asyncio.ensure_future(other_task())
        await asyncio.sleep(0)
        while await sub.next(timeout=0.3) is not None:
            events.append("m")
        done = True
        await ticker
        return events

    events = asyncio.run(drain())
    runs = [len(r) for r in "".join(events).split("t") if r]
    assert sum(runs) >= 10, f"only {sum(runs)} messages arrived"
    assert max(runs) == 1, f"{max(runs)} messages were handled without the loop running anything else"
