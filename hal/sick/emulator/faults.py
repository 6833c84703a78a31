"""Fault injection: `crc=P,truncate=P,garbage=P,drop=P` on the measured-value stream, and
`request_crc=P` on the host's requests.

- crc: one byte of the telegram is flipped, so its CRC fails;
- truncate: the telegram stops at a random point (the next one follows directly);
- garbage: 1..32 random bytes are put on the line before the telegram;
- drop: the scan is not sent at all (its scan index is missing);
- request_crc: a request arrives damaged, so the device answers NAK (listing 4.3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KINDS = ("crc", "truncate", "garbage", "drop", "request_crc")


class FaultSpecError(ValueError):
    pass


@dataclass(frozen=True)
class Faults:
    crc: float = 0.0
    truncate: float = 0.0
    garbage: float = 0.0
    drop: float = 0.0
    request_crc: float = 0.0  # a request damaged on its way to the device: it answers NAK

    @classmethod
    def parse(cls, spec: str) -> Faults:
        """'crc=0.01,truncate=0.01' -> Faults; errors name the bad item."""
        values: dict[str, float] = {}
        for item in filter(None, (s.strip() for s in spec.split(","))):
            key, sep, val = item.partition("=")
            if not sep or key not in KINDS:
                raise FaultSpecError(f"fault {item!r}: expected KIND=P with KIND one of "
                                     f"{', '.join(KINDS)}")
            if key in values:
                raise FaultSpecError(f"fault {item!r}: {key} is given twice")
            try:
                p = float(val)
            except ValueError:
                raise FaultSpecError(f"fault {item!r}: {val!r} is not a number") from None
            if not 0.0 <= p <= 1.0:  # also refuses nan
                raise FaultSpecError(f"fault {item!r}: probability {val.strip()} is not a "
                                     "number from 0 to 1")
            values[key] = p
        return cls(**values)


@dataclass(frozen=True)
class Damage:
    """What happened to one telegram, for the emulator's statistics."""

    dropped: bool = False
    crc: bool = False
    truncated: bool = False
    garbage: int = 0


def apply(faults: Faults, frame: bytes, rng: np.random.Generator) -> tuple[bytes, Damage]:
    """The bytes to send in place of `frame`."""
    if faults.drop and rng.random() < faults.drop:
        return b"", Damage(dropped=True)
    out = bytearray(frame)
    crc = truncated = False
    garbage = b""
    if faults.crc and rng.random() < faults.crc:
        pos = int(rng.integers(5, len(out) - 2))  # a data byte: the frame still looks plausible
        out[pos] ^= 1 << int(rng.integers(0, 8))
        crc = True
    if faults.truncate and rng.random() < faults.truncate:
        del out[int(rng.integers(1, len(out) - 1)):]
        truncated = True
    if faults.garbage and rng.random() < faults.garbage:
        garbage = rng.integers(0, 256, int(rng.integers(1, 33)), dtype=np.uint8).tobytes()
    return garbage + bytes(out), Damage(False, crc, truncated, len(garbage))
