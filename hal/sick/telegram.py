"""The LMS2xx telegram frame (telegram listing 4.2, Tables 4-2 and 4-4).

    STX(02h) | address | length (WORD, little-endian) | command | data ... | [status] | CRC16 (LE)

`length` counts command + data (+ status in replies), not the CRC. Replies carry the address
plus 80h and the command plus 80h (except 90h/91h after a reset, 7.3.3).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from hal.sick.crc import crc16

STX = 0x02
ACK = 0x06
NAK = 0x15
REPLY_BIT = 0x80
HOST_ADDRESS = 0x00  # broadcast address; the device default (listing 10.6)
MAX_LENGTH = 812  # longest response telegram of any LMS2xx (listing 4.2)
DEFAULT_STATUS = 0x10  # "LMS type 6", no error (listing 8.1, Table 8-3)


class TelegramError(ValueError):
    """A byte string is not a well-formed telegram."""


@dataclass(frozen=True, slots=True)
class Telegram:
    """One decoded telegram. `status` is None for requests (the host sends none)."""

    address: int
    command: int
    data: bytes = b""
    status: int | None = None

    @property
    def is_reply(self) -> bool:
        return self.status is not None

    def encode(self) -> bytes:
        body = bytes([self.command]) + self.data
        if self.status is not None:
            body += bytes([self.status])
        head = struct.pack("<BBH", STX, self.address, len(body))
        frame = head + body
        return frame + struct.pack("<H", crc16(frame))


def request(command: int, data: bytes = b"", address: int = HOST_ADDRESS) -> bytes:
    """A send telegram (host to device)."""
    return Telegram(address, command, data).encode()


def reply(command: int, data: bytes = b"", status: int = DEFAULT_STATUS,
          address: int = HOST_ADDRESS | REPLY_BIT) -> bytes:
    """A response telegram (device to host); `command` is the response code (request + 80h)."""
    return Telegram(address, command, data, status).encode()


def decode(frame: bytes, *, is_reply: bool) -> Telegram:
    """Check and split one complete frame; raises TelegramError naming what is wrong."""
    if len(frame) < 7 - (0 if is_reply else 1):
        raise TelegramError(f"frame of {len(frame)} bytes is too short")
    if frame[0] != STX:
        raise TelegramError(f"frame starts with {frame[0]:02X}h, not STX 02h")
    (length,) = struct.unpack_from("<H", frame, 2)
    if len(frame) != 4 + length + 2:
        raise TelegramError(f"length field {length} does not match a {len(frame)}-byte frame")
    want = crc16(frame[:-2])
    (got,) = struct.unpack_from("<H", frame, len(frame) - 2)
    if want != got:
        raise TelegramError(f"CRC {got:04X}h, computed {want:04X}h")
    body = frame[4:-2]
    if is_reply:
        if len(body) < 2:
            raise TelegramError("reply without a status byte")
        return Telegram(frame[1], body[0], bytes(body[1:-1]), body[-1])
    return Telegram(frame[1], body[0], bytes(body[1:]))
