"""The 34-byte LMS configuration of commands 77h / replies F4h and F7h (telegram listing
6.3, 7.43, 7.46.1 and Table 7-122, blocks A to A4)."""

from __future__ import annotations

import struct
from dataclasses import asdict, dataclass, replace

from hal.sick.ranges import UNIT_CM, RangeCoding

_LAYOUT = struct.Struct("<HHBBBBBBBBB5s5s5sBBHH")
SIZE = _LAYOUT.size  # 34
REALTIME_INDICES = 0x02  # block C bit 1: append scan and telegram counters


@dataclass(frozen=True, slots=True)
class LmsConfig:
    blanking: int = 0
    peak_threshold: int = 0x0046  # low byte stop threshold, high byte sensitivity
    availability: int = 0x00
    measuring_mode: int = 0x00
    unit: int = UNIT_CM
    temporary_field: int = 0
    subtractive_fields: int = 0
    multiple_evaluation: int = 2
    restart: int = 2
    restart_time: int = 2
    multiple_evaluation_suppressed: int = 0
    contour_a: bytes = bytes([0, 0x0A, 0x0A, 0x50, 0x64])
    contour_b: bytes = bytes([0, 0x0A, 0x0A, 0x50, 0x64])
    contour_c: bytes = bytes([0, 0x0A, 0x0A, 0x50, 0x64])
    pixel_oriented: int = 0
    single_value_mode: int = 0
    restart_times_bc: int = 0
    multiple_evaluation_dazzle: int = 2

    @property
    def realtime_indices(self) -> bool:
        return bool(self.availability & REALTIME_INDICES)

    @property
    def coding(self) -> RangeCoding:
        return RangeCoding(self.measuring_mode, self.unit)

    def encode(self) -> bytes:
        return _LAYOUT.pack(*asdict(self).values())

    @classmethod
    def decode(cls, data: bytes) -> LmsConfig:
        """From the data of F4h (or of 77h); older firmware sends fewer bytes (6.3 note)."""
        if len(data) < SIZE:
            data = data + LmsConfig().encode()[len(data):]
        return cls(*_LAYOUT.unpack(data[:SIZE]))

    def with_wanted(self, *, measuring_mode: int, unit: int, realtime_indices: bool) -> LmsConfig:
        """This configuration with the driver's wanted fields; the rest is kept as found."""
        avail = (self.availability | REALTIME_INDICES) if realtime_indices else (
            self.availability & ~REALTIME_INDICES)
        return replace(self, measuring_mode=measuring_mode, unit=unit, availability=avail)
