"""CRC16 of an LMS2xx telegram (telegram listing section 9).

Not a textbook CRC: each step shifts the register left with polynomial 8005h, then XORs in the
current byte *and* the previous one (as the high byte). The recurrence is linear over GF(2), so
crc = XOR over n of x^(N-1-n) * d_n mod P with d_n = b_n | b_(n-1) << 8; `crc16` evaluates that
sum with per-position tables in numpy (a 561-byte scan costs microseconds, not a Python loop).
"""

from __future__ import annotations

import numpy as np

_POLY = 0x8005
MAX_TABLE = 1024  # longest telegram the tables cover (the listing's maximum is 812 + CRC)
_SHORT = 48  # below this the plain loop is cheaper than numpy's call overhead


def crc16_reference(data: bytes | bytearray | memoryview) -> int:
    """The listing's ANSI C `CreateCRC`, transcribed byte by byte."""
    crc = 0
    prev = 0
    for byte in bytes(data):
        if crc & 0x8000:
            crc = ((crc & 0x7FFF) << 1) ^ _POLY
        else:
            crc <<= 1
        crc ^= byte | (prev << 8)
        prev = byte
    return crc


def _times_x(v: np.ndarray) -> np.ndarray:
    carry = (v & 0x8000) != 0
    out = (v << 1) & 0xFFFF
    return np.where(carry, out ^ _POLY, out).astype(np.uint16)


def _tables() -> np.ndarray:
    """T[k, v] = x^k * v mod P for every 16-bit value v is too big; keep low/high byte parts."""
    lo = np.arange(256, dtype=np.uint32)
    hi = lo << 8
    t = np.empty((2, MAX_TABLE, 256), dtype=np.uint16)
    cur_lo, cur_hi = lo.astype(np.uint16), hi.astype(np.uint16)
    for k in range(MAX_TABLE):
        t[0, k], t[1, k] = cur_lo, cur_hi
        cur_lo, cur_hi = _times_x(cur_lo), _times_x(cur_hi)
    return t


_T = _tables()


def crc16(data: bytes | bytearray | memoryview) -> int:
    """The checksum of `data` (STX up to and including the status byte)."""
    n = len(data)
    if n < _SHORT or n > MAX_TABLE:
        return crc16_reference(data)
    b = np.frombuffer(bytes(data), dtype=np.uint8)
    powers = np.arange(n - 1, -1, -1)
    acc = np.bitwise_xor.reduce(_T[0, powers, b])
    acc ^= np.bitwise_xor.reduce(_T[1, powers[1:], b[:-1]])
    return int(acc)
