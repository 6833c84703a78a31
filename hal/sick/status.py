"""The 152-byte status of reply B1h (telegram listing 7.6.2, Table 7-33 blocks A to C7).

The listing's blocks add up to 146 bytes while its example telegram (Table 7-34) carries 152:
three undocumented words sit between block I and block J (motor revolutions). Their position
is the one other LMS2xx drivers read real devices with (block J at data byte 66, the baud word
of B2 at 115).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

SIZE = 152

# data offsets of the fields used here (data = bytes after the response byte, before status)
_OFF = {
    "software_version": (0, "7s"), "operating_mode": (7, "B"), "device_status": (8, "B"),
    "variant": (11, "B"), "motor_rev_us": (66, "H"), "measuring_mode": (101, "B"),
    "scan_angle": (106, "H"), "angular_resolution": (108, "H"), "restart_mode": (110, "B"),
    "restart_time": (111, "H"), "baud_code": (115, "H"), "evaluation_number": (117, "B"),
    "permanent_baud": (118, "B"), "address": (119, "B"), "field_set": (120, "B"),
    "unit": (121, "B"), "laser_on": (122, "B"), "boot_version": (123, "7s"),
}

BAUD_CODES = {500000: 0x8001, 38400: 0x8019, 19200: 0x8033, 9600: 0x8067}  # block B2
BAUD_OF_CODE = {v: k for k, v in BAUD_CODES.items()}


@dataclass(frozen=True, slots=True)
class LmsStatus:
    software_version: str = "X01.27 "
    operating_mode: int = 0x25
    device_status: int = 0
    variant: int = 0
    motor_rev_us: int = 148  # 1/90 of a 13.32 ms rotation, in microseconds
    measuring_mode: int = 0
    scan_angle: int = 90
    angular_resolution: int = 50  # 1/100 deg
    restart_mode: int = 2
    restart_time: int = 2
    baud: int = 9600
    evaluation_number: int = 2
    permanent_baud: int = 0
    address: int = 0
    field_set: int = 1
    unit: int = 0
    laser_on: int = 1
    boot_version: str = "X01.00 "

    def encode(self) -> bytes:
        buf = bytearray(SIZE)
        for name, (off, fmt) in _OFF.items():
            if name == "baud_code":
                value: object = BAUD_CODES[self.baud]
            else:
                value = getattr(self, name)
            if fmt == "7s":
                value = str(value).encode("ascii")[:7].ljust(7, b" ")
            struct.pack_into("<" + fmt, buf, off, value)
        return bytes(buf)

    @classmethod
    def decode(cls, data: bytes) -> LmsStatus:
        if len(data) < SIZE:
            raise ValueError(f"B1h status has {len(data)} data bytes, expected {SIZE}")
        values: dict[str, object] = {}
        for name, (off, fmt) in _OFF.items():
            (value,) = struct.unpack_from("<" + fmt, data, off)
            if fmt == "7s":
                value = value.decode("ascii", "replace")
            if name == "baud_code":
                values["baud"] = BAUD_OF_CODE.get(int(value), 0)
            else:
                values[name] = value
        return cls(**values)  # type: ignore[arg-type]
