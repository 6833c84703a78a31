"""Streaming telegram parser: bytes in, telegrams and handshakes out (telegram listing 4.2-4.3).

The host synchronises on STX + address + a plausible length + a valid CRC (listing 4.2, "help
functions"). Everything else is a fault and is counted:

- garbage: bytes outside any frame (skipped while resynchronising);
- crc: a complete frame whose CRC is wrong;
- truncated: a frame cut short - by a host request (a request interrupts the device, 4.3), or
  by a dead line. Detected when a later complete, valid frame starts inside its claimed length,
  or when the owner calls `expire()` after a silence.

ACK (06h) and NAK (15h) are reported only where a frame could start, so a 06h or 15h inside a
telegram's data never looks like a handshake. Pure: no clock, no I/O.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

from hal.sick.crc import crc16
from hal.sick.telegram import ACK, MAX_LENGTH, NAK, REPLY_BIT, STX, Telegram


@dataclass(frozen=True, slots=True)
class Handshake:
    """A lone ACK or NAK byte between frames."""

    ack: bool


@dataclass(frozen=True, slots=True)
class BadFrame:
    """A complete frame with a wrong CRC (reported only if the parser is asked to)."""

    address: int


Event = Telegram | Handshake | BadFrame


@dataclass
class ParserStats:
    telegrams: int = 0
    crc_errors: int = 0
    truncated: int = 0
    garbage_bytes: int = 0
    resyncs: int = 0  # runs of skipped bytes before a frame was found again
    acks: int = 0
    naks: int = 0

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


@dataclass
class StreamParser:
    """Parses replies (`replies=True`, the driver) or requests (the emulator's side)."""

    replies: bool = True
    report_bad_frames: bool = False
    # Replies come from 80h + the device's address; None accepts any. Knowing it keeps the
    # "02 C4" of a C4h's own length field from looking like a frame start.
    address: int | None = 0
    stats: ParserStats = field(default_factory=ParserStats)
    _buf: bytearray = field(default_factory=bytearray)
    _skipping: bool = False
    _suspect: int = 0  # leading bytes that lie inside a frame whose CRC failed
    _rejected: set[int] = field(default_factory=set)  # look-ahead offsets known to be invalid
    # Offset just past the last complete frame in the most recent feed, counted from the end
    # of that feed: lets the caller timestamp the last byte of each telegram.
    last_tail: list[int] = field(default_factory=list)

    @property
    def pending(self) -> int:
        """Bytes held back waiting for the rest of a frame."""
        return len(self._buf)

    @property
    def missing(self) -> int:
        """Bytes still to come for the frame begun at the head of the buffer (0 if none)."""
        if not self._buf or self._buf[0] != STX:
            return 0
        total = self._plausible(0)
        return max(0, total - len(self._buf)) if total > 0 else 0

    def _plausible(self, pos: int) -> int:
        """Total frame size if a header at `pos` is plausible, 0 if not, -1 if too short."""
        buf = self._buf
        if len(buf) - pos < 5:
            return -1
        addr = buf[pos + 1]
        if self.replies != bool(addr & REPLY_BIT):
            return 0
        if self.replies and self.address is not None and addr != REPLY_BIT | self.address:
            return 0
        (length,) = struct.unpack_from("<H", buf, pos + 2)
        min_len = 2 if self.replies else 1
        if not (min_len <= length <= MAX_LENGTH):
            return 0
        cmd = buf[pos + 4]
        if self.replies != (cmd >= 0x80):
            return 0
        return 4 + length + 2

    def _valid(self, pos: int, total: int) -> bool:
        buf = self._buf
        (got,) = struct.unpack_from("<H", buf, pos + total - 2)
        return crc16(memoryview(buf)[pos:pos + total - 2]) == got

    def _skip(self, n: int) -> None:
        if n <= 0:
            return
        if not self._skipping:
            self.stats.resyncs += 1
            self._skipping = True
        self.stats.garbage_bytes += n
        self._consume(n)

    def _consume(self, n: int) -> None:
        del self._buf[:n]
        self._suspect = max(0, self._suspect - n)
        self._rejected = {p - n for p in self._rejected if p >= n}

    def _marker(self) -> bytes:
        """What a frame start looks like: STX, plus the reply address when it is known."""
        if self.replies and self.address is not None:
            return bytes([STX, REPLY_BIT | self.address])
        return bytes([STX])

    def _complete_frame_after(self, start: int) -> int:
        """Offset of the first complete valid frame beginning after `start`, or -1."""
        buf = self._buf
        marker = self._marker()
        pos = start
        while True:
            pos = buf.find(marker, pos)
            if pos < 0:
                return -1
            if pos not in self._rejected:
                total = self._plausible(pos)
                if total > 0 and len(buf) - pos >= total:
                    if self._valid(pos, total):
                        return pos
                    self._rejected.add(pos)
                elif total == 0:
                    self._rejected.add(pos)
            pos += 1

    def _header_within(self, start: int, end: int) -> int:
        """Offset of the first plausible header in [start, end), or -1."""
        marker = self._marker()
        pos = start
        while True:
            pos = self._buf.find(marker, pos, end)
            if pos < 0:
                return -1
            if self._plausible(pos) > 0:
                return pos
            pos += 1

    def feed(self, data: bytes | bytearray | memoryview) -> list[Event]:
        """Add received bytes; return every event now complete, oldest first."""
        self._buf += data
        fed_end = len(self._buf)  # offset of the end of this feed within the buffer
        events: list[Event] = []
        self.last_tail = []
        consumed = 0  # bytes removed from the front during this call
        buf = self._buf
        while buf:
            b0 = buf[0]
            if b0 in (ACK, NAK) and self._suspect and len(buf) > 1 and buf[1] != STX:
                # Resynchronising through a damaged frame's data: a handshake is believed
                # only where a reply could follow it (STX next) or at the end of the bytes.
                self._skip(1)
                consumed += 1
                continue
            if b0 in (ACK, NAK):
                ack = b0 == ACK
                if ack:
                    self.stats.acks += 1
                else:
                    self.stats.naks += 1
                events.append(Handshake(ack))
                self._skipping = False
                self._consume(1)
                consumed += 1
                continue
            if b0 != STX:
                nxt = self._next_start(1)
                n = nxt if nxt >= 0 else len(buf)
                self._skip(n)
                consumed += n
                continue
            total = self._plausible(0)
            if total < 0:
                break  # header not complete yet
            if total == 0:
                self._skip(1)
                consumed += 1
                continue
            if len(buf) < total:
                later = self._complete_frame_after(1)
                if later < 0:
                    break  # wait for the rest
                self.stats.truncated += 1
                self._skip(later)
                consumed += later
                continue
            if not self._valid(0, total):
                inner = self._header_within(1, total)
                if inner > 0 and not self._suspect:
                    # another frame starts inside this one's claimed length: this one was
                    # cut short and the next followed (a request, or a dead line, 4.3)
                    self.stats.truncated += 1
                    self._skip(inner)
                    consumed += inner
                    continue
                if not self._suspect:  # a header inside a failed frame is not a frame
                    self.stats.crc_errors += 1
                    if self.report_bad_frames:
                        events.append(BadFrame(buf[1]))
                later = self._complete_frame_after(1)
                n = later if later > 0 else 1
                self._suspect = max(self._suspect, total)
                self._skip(n)
                consumed += n
                continue
            body = bytes(buf[4:total - 2])
            if self.replies:
                tel = Telegram(buf[1], body[0], body[1:-1], body[-1])
            else:
                tel = Telegram(buf[1], body[0], body[1:])
            events.append(tel)
            self.stats.telegrams += 1
            self._skipping = False
            self._consume(total)
            consumed += total
            self.last_tail.append(fed_end - consumed)
        return events

    def _next_start(self, start: int) -> int:
        """First offset >= start holding a byte that may begin an event."""
        buf = self._buf
        best = -1
        for marker in (b"\x02", b"\x06", b"\x15"):
            p = buf.find(marker, start)
            if p >= 0 and (best < 0 or p < best):
                best = p
        return best

    def clear(self) -> None:
        """Forget buffered bytes without counting them (the port was flushed or reopened)."""
        self._buf.clear()
        self._rejected.clear()
        self._skipping = False
        self._suspect = 0

    def expire(self) -> None:
        """The line went quiet mid-frame: drop what is buffered as a truncated telegram."""
        if self._buf:
            if self._buf[0] == STX and self._plausible(0) != 0:
                self.stats.truncated += 1
                self._consume(len(self._buf))
            else:
                self._skip(len(self._buf))
