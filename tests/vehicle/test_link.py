"""The Link on real loopback UDP sockets: accepted peers only, bad datagrams dropped and counted."""

from __future__ import annotations

import asyncio
import socket
import struct

import pytest

from hal.vehicle import protocol as p
from hal.vehicle.link import Link, parse_addr
from tests.vehicle.paths import crumbs, curve_xy


def _udp() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    return s


async def _settle(link: Link, total: int, timeout: float = 3.0) -> None:
    """Wait until the link has seen `total` datagrams (accepted or dropped)."""
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout
    while loop.time() < end:
        s = link.stats
        if s.received + sum(s.dropped.values()) >= total:
            return
        await asyncio.sleep(0.01)
    raise AssertionError(f"only {link.stats.as_dict()} after {timeout} s")


def test_parse_addr() -> None:
    assert parse_addr("localhost:5000") == ("127.0.0.1", 5000)
    for bad in ("5000", "host:port", "127.0.0.1:70000"):
        with pytest.raises(ValueError, match=bad.split(":")[-1]):
            parse_addr(bad)


def test_drops_and_counts_every_kind_of_bad_datagram() -> None:
    async def main() -> None:
        peer, stranger = _udp(), _udp()
        link = Link(("127.0.0.1", 0), None, [peer.getsockname()], [p.MsgType.BREADCRUMBS])
        addr = await link.open()
        try:
            good = p.encode_breadcrumbs(crumbs(curve_xy(), 5.0), 1)
            state = p.encode_state(p.WireState(stamp=1, latitude=1.0, longitude=2.0, heading=3.0), 2)
            sends = [
                (peer, good),  # accepted, seq 1
                (stranger, good),  # unknown peer
                (peer, b"garbage that is no datagram of ours"),  # malformed
                (peer, b"DXVL" + bytes([2]) + good[5:]),  # unknown version
                (peer, b"DXVL\x01\x07" + good[6:]),  # unknown type
                (peer, good[:12] + b"\x00" * (p.MAX_DATAGRAM + 100)),  # oversized
                (peer, state),  # valid but not wanted at this end
                (peer, good),  # seq 1 again: stale
                (peer, p.encode_breadcrumbs(crumbs(curve_xy(), 5.0), 4)),  # seq 4: 2 lost
            ]
            for sock, data in sends:
                sock.sendto(data, addr)
            await _settle(link, len(sends))
            s = link.stats
            assert s.received == 2 and s.lost == 2
            assert {k: v for k, v in s.dropped.items() if v} == {
                "peer": 1, "malformed": 1, "version": 1, "type": 1, "oversized": 1, "unwanted": 1, "stale": 1}
            first, second = await link.recv(1.0), await link.recv(1.0)
            assert first is not None and second is not None
            assert (first.sequence, second.sequence) == (1, 4)
            assert isinstance(first.message, p.WireBreadcrumbs) and first.source == peer.getsockname()
            assert await link.recv(0.05) is None
        finally:
            link.close()
            peer.close()
            stranger.close()

    asyncio.run(asyncio.wait_for(main(), 10))


def test_any_port_of_a_peer_host_and_sending() -> None:
    async def main() -> None:
        rx = _udp()
        rx.settimeout(2.0)
        link = Link(("127.0.0.1", 0), rx.getsockname(), [("127.0.0.1", 0)], [p.MsgType.STATE])
        addr = await link.open()
        try:
            st_ = p.WireState(stamp=5, latitude=1.0, longitude=2.0, heading=3.0)
            link.send_bytes(p.encode_state(st_, link.next_sequence()))
            data, src = rx.recvfrom(65536)
            assert src == addr and p.decode(data)[1] == st_
            rx.sendto(p.encode_state(st_, 9), addr)  # port 0 in the peer list: any port of that host
            got = await link.recv(2.0)
            assert got is not None and got.message == st_ and link.stats.sent == 1
        finally:
            link.close()
            rx.close()

    asyncio.run(asyncio.wait_for(main(), 10))


def test_header_is_twelve_bytes() -> None:
    assert p.HEADER.size == 12 == struct.calcsize("!4sBBHI")


def test_receiver_sequence_rules() -> None:
    from hal.vehicle.link import Receiver

    peer = ("127.0.0.1", 9000)
    rx = Receiver([peer], [p.MsgType.STATE])
    st_ = p.WireState(stamp=1, latitude=1.0, longitude=2.0, heading=3.0)

    def feed(seq: int, now: float) -> bool:
        return rx.feed(p.encode_state(st_, seq), peer, now) is not None

    assert feed(500, 0.0) and feed(503, 0.1)  # 501, 502 lost
    assert not feed(502, 0.2) and not feed(503, 0.3)  # overtaken, duplicate
    assert not feed(1, 0.5)  # a jump back soon after: still taken as stale
    assert feed(1, 1.6)  # silent for over a second: the sender restarted
    assert feed(2, 1.7) and feed(1, 1.8 + 2.0)
    assert feed(10**6, 3.9) and feed(5, 4.0)  # a jump back of >= 1024: a restart too
    assert rx.stats.lost == 2 + (10**6 - 2) and rx.stats.dropped["stale"] == 3


def test_recv_cancelled_as_a_datagram_arrives_is_cancelled() -> None:
    """A datagram and a cancel in one loop iteration (a shutdown while the controller streams):
    asyncio.wait_for on Python 3.11 returned the datagram and swallowed the cancel, so the
    caller's loop went on; recv must raise CancelledError."""
    from hal.vehicle.link import Received

    async def main() -> None:
        link = Link(("127.0.0.1", 0), None, [], [p.MsgType.STATE])
        await link.open()
        try:
            task = asyncio.ensure_future(link.recv(5.0))
            await asyncio.sleep(0.05)  # recv now waits on its queue
            link._queue.put_nowait(Received(p.MsgType.STATE, 1, None, ("127.0.0.1", 9)))
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
        finally:
            link.close()

    asyncio.run(main())
