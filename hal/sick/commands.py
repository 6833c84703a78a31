"""Send telegrams the driver uses (telegram listing 7.4.1, 7.6.1, 7.15.1, 7.24.1, 7.43.1, 7.46.1).

3Bh (variant switch) is deliberately absent: it is not valid on the LMS291-S14 (7.16.1).
"""

from __future__ import annotations

import struct

from hal.sick.config import LmsConfig
from hal.sick.telegram import HOST_ADDRESS, request

SWITCH_MODE = 0x20
REQUEST_SCAN = 0x30
REQUEST_STATUS = 0x31
REQUEST_TYPE = 0x3A
VARIANT_SWITCH = 0x3B
REQUEST_RANGE_REFLECTIVITY = 0x44
REQUEST_CONFIG = 0x74
CONFIGURE = 0x77
RESET = 0x10

# 20h sub-commands
MODE_INSTALLATION = 0x00
MODE_DIAGNOSIS = 0x10
MODE_STREAM_ALL = 0x24
MODE_ON_REQUEST = 0x25  # also "stop streaming"
MODE_TEST_PASSWORD = 0x30
MODE_STREAM_RANGE_REFLECTIVITY = 0x50  # S14 only
BAUD_SUBCOMMANDS = {38400: 0x40, 19200: 0x41, 9600: 0x42, 500000: 0x48}  # group D
BAUD_OF_SUBCOMMAND = {v: k for k, v in BAUD_SUBCOMMANDS.items()}
DEFAULT_PASSWORD = b"SICK_LMS"
BEAMS = 181


def installation_mode(password: bytes = DEFAULT_PASSWORD, address: int = HOST_ADDRESS) -> bytes:
    if len(password) != 8:
        raise ValueError(f"an LMS password is exactly 8 bytes, not {len(password)}: {password!r}")
    return request(SWITCH_MODE, bytes([MODE_INSTALLATION]) + password, address)


def on_request_mode(address: int = HOST_ADDRESS) -> bytes:
    """20h 25h: measured values only on request - the way to stop any stream."""
    return request(SWITCH_MODE, bytes([MODE_ON_REQUEST]), address)


def set_baud(baud: int, address: int = HOST_ADDRESS) -> bytes:
    if baud not in BAUD_SUBCOMMANDS:
        raise ValueError(f"the LMS2xx has no {baud} Bd; choose one of {sorted(BAUD_SUBCOMMANDS)}")
    return request(SWITCH_MODE, bytes([BAUD_SUBCOMMANDS[baud]]), address)


def stream_range_reflectivity(first: int = 1, last: int = BEAMS,
                              address: int = HOST_ADDRESS) -> bytes:
    """20h 50h: stream every scan's 181 ranges and reflectivity of beams first..last."""
    if not 1 <= first <= last <= BEAMS:
        raise ValueError(f"reflectivity range {first}..{last} is outside 1..{BEAMS}")
    return request(SWITCH_MODE, struct.pack("<BHH", MODE_STREAM_RANGE_REFLECTIVITY, first, last),
                   address)


def request_range_reflectivity(first: int = 1, last: int = BEAMS,
                               address: int = HOST_ADDRESS) -> bytes:
    """44h: one scan of ranges plus reflectivity (reply C4h)."""
    return request(REQUEST_RANGE_REFLECTIVITY, struct.pack("<HH", first, last), address)


def request_status(address: int = HOST_ADDRESS) -> bytes:
    return request(REQUEST_STATUS, b"", address)


def request_type(address: int = HOST_ADDRESS) -> bytes:
    return request(REQUEST_TYPE, b"", address)


def request_config(address: int = HOST_ADDRESS) -> bytes:
    return request(REQUEST_CONFIG, b"", address)


def configure(config: LmsConfig, address: int = HOST_ADDRESS) -> bytes:
    """77h: write the configuration to the EEPROM (installation mode only)."""
    return request(CONFIGURE, config.encode(), address)
