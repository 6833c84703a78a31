"""Decoders of the replies the driver uses, and encoders of the same for the emulator
(telegram listing 7.3.2-7.3.4 (90h, 91h, 92h), 7.4.2 (A0h), 7.5.2 (B0h), 7.6.2 (B1h),
7.15.2 (BAh), 7.24.2 (C4h), 7.43.2 (F4h), 7.46.2 (F7h)).

Each decoder takes a `Telegram` whose CRC is already checked and returns a small value object;
a reply whose layout is wrong raises `ReplyError`. C4h decoding is vectorised: the 181 range
words are one numpy view.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from hal.sick.config import LmsConfig
from hal.sick.ranges import RangeCoding, decode_ranges, encode_ranges
from hal.sick.status import LmsStatus
from hal.sick.telegram import Telegram

POWER_ON = 0x90
RESET_CONFIRMED = 0x91
REJECTED = 0x92  # correct frame, command not allowed now (7.3.4)
MODE_SWITCHED = 0xA0
SCAN = 0xB0
STATUS = 0xB1
TYPE = 0xBA
RANGE_REFLECTIVITY = 0xC4
CONFIG = 0xF4
CONFIGURED = 0xF7


class ReplyError(ValueError):
    pass


def _expect(tel: Telegram, code: int) -> bytes:
    if tel.command != code:
        raise ReplyError(f"expected reply {code:02X}h, got {tel.command:02X}h")
    return tel.data


def mode_switched(tel: Telegram) -> bool:
    """A0h: True if the mode switch succeeded (00h); 01h is a wrong password or a fault."""
    data = _expect(tel, MODE_SWITCHED)
    if len(data) != 1:
        raise ReplyError(f"A0h carries {len(data)} data bytes, expected 1")
    return data[0] == 0


def reset_confirmed(tel: Telegram) -> bool:
    """91h: the device accepted 10h and resets; 90h follows (7.3.3)."""
    return tel.command == RESET_CONFIRMED and not tel.data


def rejected(tel: Telegram) -> bool:
    """92h: a correct frame with a command the device cannot carry out now (7.3.4)."""
    return tel.command == REJECTED


def text(tel: Telegram, code: int) -> str:
    """90h power-on string or BAh type string, e.g. 'LMS291;S14;X01.27'."""
    return _expect(tel, code).decode("ascii", "replace").strip()


def status(tel: Telegram) -> LmsStatus:
    return LmsStatus.decode(_expect(tel, STATUS))


def config(tel: Telegram) -> LmsConfig:
    """F4h: the stored configuration."""
    return LmsConfig.decode(_expect(tel, CONFIG))


def configured(tel: Telegram) -> tuple[bool, LmsConfig]:
    """F7h: (accepted, the configuration now active)."""
    data = _expect(tel, CONFIGURED)
    if not data:
        raise ReplyError("F7h without its acceptance byte")
    return data[0] == 1, LmsConfig.decode(data[1:])


@dataclass(frozen=True, slots=True)
class RawScan:
    """One C4h (or B0h) scan as sent: metres with NaN, flag codes, reflectivity 0..255."""

    ranges_m: np.ndarray  # float32 (181,)
    flags: np.ndarray  # uint16 (181,) RangeFlag codes
    reflectivity: np.ndarray  # uint8 (181,), 0 outside first..last
    first: int  # 1-based first beam with reflectivity
    last: int
    unit_bits: int  # bits 14-15 of the count word: 0 cm, 1 mm
    scan_index: int | None  # modulo 256; None without real-time indices
    telegram_index: int | None


def range_reflectivity(tel: Telegram, coding: RangeCoding) -> RawScan:
    """C4h: 181 range words, the reflectivity sub-range, optional real-time indices."""
    data = _expect(tel, RANGE_REFLECTIVITY)
    if len(data) < 2:
        raise ReplyError("C4h without its count word")
    (count_word,) = struct.unpack_from("<H", data, 0)
    n = count_word & 0x03FF
    head = 2 + 2 * n
    if len(data) < head + 6:
        raise ReplyError(f"C4h of {len(data)} data bytes cannot hold {n} ranges")
    words = np.frombuffer(data, dtype="<u2", count=n, offset=2)
    n_refl, first, last = struct.unpack_from("<HHH", data, head)
    n_refl &= 0x03FF
    body = head + 6
    rest = len(data) - body - n_refl
    if n_refl != last - first + 1 or not 1 <= first <= last <= n or rest not in (0, 2):
        raise ReplyError(f"C4h reflectivity {first}..{last} ({n_refl} values) does not fit "
                         f"{len(data)} data bytes")
    refl = np.zeros(n, dtype=np.uint8)
    refl[first - 1:last] = np.frombuffer(data, dtype=np.uint8, count=n_refl, offset=body)
    ranges, flags = decode_ranges(words, coding)
    idx = (data[-2], data[-1]) if rest == 2 else (None, None)
    return RawScan(ranges, flags, refl, first, last, count_word >> 14, idx[0], idx[1])


def encode_range_reflectivity(ranges_m: np.ndarray, reflectivity: np.ndarray,
                              coding: RangeCoding, first: int = 1, last: int = 181,
                              indices: tuple[int, int] | None = None,
                              flags: np.ndarray | None = None) -> bytes:
    """The data of a C4h reply (emulator side)."""
    words = encode_ranges(ranges_m, coding, flags).astype("<u2")
    n = len(words)
    count_word = n | (coding.unit << 14)
    refl = np.asarray(reflectivity, dtype=np.uint8)[first - 1:last]
    out = struct.pack("<H", count_word) + words.tobytes()
    out += struct.pack("<HHH", len(refl), first, last) + refl.tobytes()
    if indices is not None:
        out += bytes([indices[0] & 0xFF, indices[1] & 0xFF])
    return out


def scan_values(tel: Telegram, coding: RangeCoding) -> tuple[np.ndarray, np.ndarray]:
    """B0h: (metres, flags) of the values sent; real-time indices, if any, are ignored."""
    data = _expect(tel, SCAN)
    if len(data) < 2:
        raise ReplyError("B0h without its count word")
    (count_word,) = struct.unpack_from("<H", data, 0)
    n = count_word & 0x03FF
    if len(data) not in (2 + 2 * n, 4 + 2 * n):
        raise ReplyError(f"B0h of {len(data)} data bytes cannot hold {n} values")
    return decode_ranges(np.frombuffer(data, dtype="<u2", count=n, offset=2), coding)
