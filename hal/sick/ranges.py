"""Range words: distance bits, flag bits and the error codes (telegram listing 3.4.1, 7.5.2,
Table 7-28, the 77h measuring modes of Table 7-122 block D, and the overflow values of 10.8).

The measuring mode fixes how many low bits hold the distance (13, 14 or 15); the rest are flag
bits (fields, dazzle, reflector levels). The unit (77h block E) is 1 cm or 1 mm. The top values
of the distance bits are error codes, never distances: with 13 bits 1FFFh no echo, 1FFEh
dazzling, 1FFDh operation overflow, 1FFBh signal-to-noise too small, 1FFAh error reading
channel 1, 1FF7h value above the maximum. With 14 or 15 bits the same codes sit at the same
distance below the all-ones value (3FFFh..., 7FFFh...); they are reported as the 13-bit code
(`RangeFlag`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topics.messages import RangeFlag

UNIT_CM = 0
UNIT_MM = 1

# 77h block D: measuring mode -> number of distance bits.
_DISTANCE_BITS = {0x00: 13, 0x01: 13, 0x02: 13, 0x03: 14, 0x04: 14, 0x05: 15, 0x06: 15, 0x0F: 15}

# Offset below the all-ones value -> flag; offsets 3, 6, 7 are not codes the listing defines,
# but they are above the largest distance (all-ones - 8), so they are never distances either.
_BY_OFFSET = np.array([
    RangeFlag.NOT_MEASURABLE, RangeFlag.DAZZLING, RangeFlag.OPERATING_OVERFLOW,
    RangeFlag.MEASURED_VALUE_OVERFLOW, RangeFlag.SIGNAL_TO_NOISE, RangeFlag.ERROR_READING_CHANNEL,
    RangeFlag.MEASURED_VALUE_OVERFLOW, RangeFlag.MEASURED_VALUE_OVERFLOW,
    RangeFlag.MEASURED_VALUE_OVERFLOW,
], dtype=np.uint16)
_OFFSET_OF = {RangeFlag.NOT_MEASURABLE: 0, RangeFlag.DAZZLING: 1, RangeFlag.OPERATING_OVERFLOW: 2,
              RangeFlag.SIGNAL_TO_NOISE: 4, RangeFlag.ERROR_READING_CHANNEL: 5,
              RangeFlag.MEASURED_VALUE_OVERFLOW: 8}


class CodingError(ValueError):
    pass


@dataclass(frozen=True, slots=True)
class RangeCoding:
    """How a range word is coded, from the configuration's measuring mode and unit."""

    measuring_mode: int = 0x00
    unit: int = UNIT_CM

    def __post_init__(self) -> None:
        if self.measuring_mode not in _DISTANCE_BITS:
            raise CodingError(f"measuring mode {self.measuring_mode:02X}h carries no distances")
        if self.unit not in (UNIT_CM, UNIT_MM):
            raise CodingError(f"measured value unit {self.unit} is reserved")

    @property
    def bits(self) -> int:
        return _DISTANCE_BITS[self.measuring_mode]

    @property
    def mask(self) -> int:
        return (1 << self.bits) - 1

    @property
    def metres_per_count(self) -> float:
        return 0.01 if self.unit == UNIT_CM else 0.001

    @property
    def max_range_m(self) -> float:
        """The largest distance the coding can carry (all-ones - 8, Table 7-28)."""
        return (self.mask - 8) * self.metres_per_count


def decode_ranges(words: np.ndarray, coding: RangeCoding) -> tuple[np.ndarray, np.ndarray]:
    """Range words -> (metres float32 with NaN where flagged, RangeFlag code per beam)."""
    mask = coding.mask
    value = words.astype(np.uint16) & np.uint16(mask)
    offset = np.uint16(mask) - value
    coded = offset <= 8
    flags = np.zeros(value.shape, dtype=np.uint16)
    flags[coded] = _BY_OFFSET[offset[coded]]
    metres = value.astype(np.float32) * np.float32(coding.metres_per_count)
    metres[coded] = np.nan
    return metres, flags


def flag_bits(words: np.ndarray, coding: RangeCoding) -> np.ndarray:
    """The bits above the distance (fields A/B/C, dazzle or reflector levels)."""
    return (words.astype(np.uint16) >> coding.bits).astype(np.uint8)


def encode_ranges(metres: np.ndarray, coding: RangeCoding,
                  flags: np.ndarray | None = None) -> np.ndarray:
    """Metres (NaN = no echo) -> range words; beyond the range gives 'value > maximum'."""
    mask = coding.mask
    m = np.asarray(metres, dtype=np.float64)
    # +inf (a beam that meets nothing) is beyond the range; nan_to_num would make it the
    # largest float, whose division overflowed with a RuntimeWarning.
    counts = np.rint(np.where(np.isfinite(m), m, 0.0) / coding.metres_per_count)
    words = np.clip(counts, 0, mask - 8).astype(np.uint16)
    words[(counts > mask - 8) | (m == np.inf)] = mask - _OFFSET_OF[RangeFlag.MEASURED_VALUE_OVERFLOW]
    words[np.isnan(m)] = mask - _OFFSET_OF[RangeFlag.NOT_MEASURABLE]
    if flags is not None:
        for flag, off in _OFFSET_OF.items():
            words[np.asarray(flags) == flag] = mask - off
    return words
