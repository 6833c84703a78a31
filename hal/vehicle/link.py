"""A UDP endpoint of the vehicle link: sends datagrams to one remote, accepts only configured
peers, and drops (and counts) everything it cannot use (thesis 5.1: the two UDP links).

`Receiver` is the pure part (bytes + source address in, message or None out, counters);
`Link` binds it to an asyncio datagram socket.
"""

from __future__ import annotations

import asyncio
import socket
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from hal.vehicle.protocol import DROP_KINDS, MAX_DATAGRAM, MsgType, ProtocolError, decode

Addr = tuple[str, int]


def parse_addr(text: str) -> Addr:
    """'host:port' -> (ip, port); the host is resolved once, here."""
    host, sep, port = text.rpartition(":")
    if not sep or not host:
        raise ValueError(f"{text!r} is not host:port")
    try:
        number = int(port)
    except ValueError:
        raise ValueError(f"{text!r}: port {port!r} is not a number") from None
    if not 0 <= number <= 65535:
        raise ValueError(f"{text!r}: port {number} is outside 0..65535")
    try:
        ip = socket.gethostbyname(host.strip("[]"))
    except OSError as exc:
        raise ValueError(f"{text!r}: cannot resolve {host!r}: {exc}") from None
    return ip, number


@dataclass
class LinkStats:
    received: int = 0  # datagrams accepted and delivered
    sent: int = 0  # datagrams the kernel took
    send_errors: int = 0  # sends the kernel refused (or errors it reported later)
    lost: int = 0  # gaps in a peer's sequence numbers
    dropped: dict[str, int] = field(default_factory=lambda: dict.fromkeys(DROP_KINDS + ("stale", "unwanted"), 0))

    def as_dict(self) -> dict[str, Any]:
        return {"received": self.received, "sent": self.sent, "send_errors": self.send_errors, "lost": self.lost,
                "dropped": dict(self.dropped)}

    def summary(self) -> str:
        """One line for a module status message."""
        dropped = ", ".join(f"{k} {v}" for k, v in self.dropped.items() if v) or "none"
        return (f"sent {self.sent}, received {self.received}, lost {self.lost}, dropped: {dropped}"
                + (f", send errors {self.send_errors}" if self.send_errors else ""))


@dataclass(frozen=True)
class Received:
    type: MsgType
    sequence: int
    message: Any
    source: Addr


#: How far back a sequence number may jump before it counts as the sender restarting.
_RESTART_GAP = 1024
#: After this long without a datagram from a peer its sequence is forgotten: a restarted
#: sender (counting from 1 again) is heard at once, not dropped as stale.
_FORGET_AFTER_S = 1.0
_SEQ_MOD = 1 << 32


class Receiver:
    """Filters datagrams: peer, size, header, body, wanted type, stale sequence."""

    def __init__(self, peers: Iterable[Addr], accept: Iterable[MsgType]) -> None:
        # A peer port of 0 accepts any source port of that host.
        self.peers = {(h, p) for h, p in peers}
        self.accept = set(accept)
        self.stats = LinkStats()
        # peer -> (last sequence accepted, arrival time of its last datagram, accepted or not)
        self._last: dict[Addr, tuple[int, float]] = {}

    def _peer_ok(self, addr: Addr) -> bool:
        return (addr[0], addr[1]) in self.peers or (addr[0], 0) in self.peers

    def feed(self, data: bytes, addr: Addr, now: float) -> Received | None:
        """One datagram from `addr` at `now` (seconds, any monotonic clock)."""
        addr = (addr[0], addr[1])
        if not self._peer_ok(addr):
            self.stats.dropped["peer"] += 1
            return None
        try:
            frame, message = decode(data)
        except ProtocolError as exc:
            self.stats.dropped[exc.kind] += 1
            return None
        if frame.type not in self.accept:
            self.stats.dropped["unwanted"] += 1
            return None
        last, heard = self._last.get(addr, (None, 0.0))
        if last is not None and now - heard <= _FORGET_AFTER_S:
            # Serial-number arithmetic (RFC 1982): the counter wraps, so 0 follows 0xFFFFFFFF.
            back = (last - frame.sequence) % _SEQ_MOD
            if back < _RESTART_GAP:  # a duplicate or a datagram overtaken by a newer one
                # Silence is measured from any datagram: a repeated one keeps the peer heard.
                self._last[addr] = (last, now)
                self.stats.dropped["stale"] += 1
                return None
            ahead = (frame.sequence - last) % _SEQ_MOD
            if ahead < _SEQ_MOD // 2:  # forward: a gap is lost datagrams; else a restart
                self.stats.lost += ahead - 1
        self._last[addr] = (frame.sequence, now)
        self.stats.received += 1
        return Received(frame.type, frame.sequence, message, addr)


class _Protocol(asyncio.DatagramProtocol):
    def __init__(self, link: Link) -> None:
        self.link = link

    def datagram_received(self, data: bytes, addr: Any) -> None:
        self.link._on_datagram(data, addr)

    def error_received(self, exc: Exception) -> None:  # a refused sendto, or ICMP port unreachable
        self.link.stats.send_errors += 1


class Link:
    """One UDP socket: `send` to the remote, `recv`/`on_message` for accepted datagrams."""

    def __init__(self, local: Addr, remote: Addr | None, peers: Iterable[Addr],
                 accept: Iterable[MsgType], on_message: Callable[[Received], None] | None = None,
                 queue_size: int = 64) -> None:
        self.local, self.remote = local, remote
        self.receiver = Receiver(peers, accept)
        self.on_message = on_message
        self._queue: asyncio.Queue[Received] = asyncio.Queue(maxsize=queue_size)
        self._transport: asyncio.DatagramTransport | None = None
        self._seq = 0

    @property
    def stats(self) -> LinkStats:
        return self.receiver.stats

    async def open(self) -> Addr:
        """Bind; returns the bound address (useful with port 0)."""
        loop = asyncio.get_running_loop()
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        # Room for a burst of oversized datagrams, so they are counted, not lost in the kernel.
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 * MAX_DATAGRAM * 8)
        sock.bind(self.local)
        sock.setblocking(False)
        transport, _ = await loop.create_datagram_endpoint(lambda: _Protocol(self), sock=sock)
        self._transport = transport  # type: ignore[assignment]
        host, port = sock.getsockname()[:2]
        self.local = (host, port)
        return self.local

    def next_sequence(self) -> int:
        self._seq = (self._seq + 1) & 0xFFFFFFFF
        return self._seq

    def send_encoded(self, encode: Callable[[int], bytes], to: Addr | None = None) -> None:
        """Send `encode(next sequence number)`. If `encode` raises, the number stays unused, so
        the receiver sees no gap (and counts nothing lost) for a message that was never sent."""
        seq = (self._seq + 1) & 0xFFFFFFFF
        data = encode(seq)
        self._seq = seq
        self.send_bytes(data, to)

    def send_bytes(self, data: bytes, to: Addr | None = None) -> None:
        target = to or self.remote
        if self._transport is None or target is None:
            raise RuntimeError("link is not open or has no remote address")
        errors = self.stats.send_errors
        # A send the kernel refuses at once reaches error_received inside sendto: not sent.
        self._transport.sendto(data, target)
        if self.stats.send_errors == errors:
            self.stats.sent += 1

    def _on_datagram(self, data: bytes, addr: Any) -> None:
        got = self.receiver.feed(data, addr, time.monotonic())
        if got is None:
            return
        if self.on_message is not None:
            self.on_message(got)
            return
        if self._queue.full():  # keep the newest: a path or a state supersedes older ones
            self._queue.get_nowait()
        self._queue.put_nowait(got)

    async def recv(self, timeout: float) -> Received | None:
        try:
            async with asyncio.timeout(timeout):
                return await self._queue.get()
        except TimeoutError:
            return None

    def close(self) -> None:
        if self._transport is not None:
            self._transport.close()
            self._transport = None
