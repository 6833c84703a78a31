"""The few V4L2 ioctls `dexlaunch camera list` and the backend need, with pure struct codecs.

Layouts are those of <linux/videodev2.h> on 64-bit Linux (v4l2_capability 104 bytes,
v4l2_fmtdesc 64, v4l2_frmsizeenum 44, v4l2_frmivalenum 52).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

_IOC_WRITE, _IOC_READ = 1, 2


def _ioc(direction: int, nr: int, size: int) -> int:
    return (direction << 30) | (size << 16) | (ord("V") << 8) | nr


CAP_FMT = struct.Struct("=16s32s32sIII12x")  # driver, card, bus_info, version, caps, device_caps
FMTDESC = struct.Struct("=III32sII12x")  # index, type, flags, description, pixelformat, mbus_code
FRMSIZE = struct.Struct("=III6I8x")  # index, pixel_format, type, union (discrete: w, h)
FRMIVAL = struct.Struct("=IIIII6I8x")  # index, pixel_format, width, height, type, union

VIDIOC_QUERYCAP = _ioc(_IOC_READ, 0, CAP_FMT.size)
VIDIOC_ENUM_FMT = _ioc(_IOC_READ | _IOC_WRITE, 2, FMTDESC.size)
VIDIOC_ENUM_FRAMESIZES = _ioc(_IOC_READ | _IOC_WRITE, 74, FRMSIZE.size)
VIDIOC_ENUM_FRAMEINTERVALS = _ioc(_IOC_READ | _IOC_WRITE, 75, FRMIVAL.size)

V4L2_CAP_VIDEO_CAPTURE = 0x00000001
V4L2_CAP_DEVICE_CAPS = 0x80000000
V4L2_BUF_TYPE_VIDEO_CAPTURE = 1
V4L2_FRMSIZE_TYPE_DISCRETE = 1
V4L2_FRMIVAL_TYPE_DISCRETE = 1


def _cstr(raw: bytes) -> str:
    return raw.split(b"\0", 1)[0].decode("utf-8", "replace")


def fourcc_str(code: int) -> str:
    return struct.pack("<I", code).decode("latin-1").rstrip("\0 ")


@dataclass(frozen=True)
class Capability:
    driver: str
    card: str
    bus_info: str
    capabilities: int
    device_caps: int

    @property
    def can_capture(self) -> bool:
        # device_caps describes this node; without it, the device-wide capabilities.
        caps = self.device_caps if self.capabilities & V4L2_CAP_DEVICE_CAPS else self.capabilities
        return bool(caps & V4L2_CAP_VIDEO_CAPTURE)


def parse_capability(buf: bytes) -> Capability:
    driver, card, bus, _version, caps, dcaps = CAP_FMT.unpack(buf)
    return Capability(_cstr(driver), _cstr(card), _cstr(bus), caps, dcaps)


def pack_fmtdesc(index: int) -> bytearray:
    return bytearray(FMTDESC.pack(index, V4L2_BUF_TYPE_VIDEO_CAPTURE, 0, b"", 0, 0))


def parse_fmtdesc(buf: bytes) -> tuple[str, str]:
    """(fourcc, description)"""
    _i, _t, _flags, desc, pixfmt, _mbus = FMTDESC.unpack(buf)
    return fourcc_str(pixfmt), _cstr(desc)


def pack_frmsize(index: int, pixfmt: int) -> bytearray:
    return bytearray(FRMSIZE.pack(index, pixfmt, 0, 0, 0, 0, 0, 0, 0))


def parse_frmsize(buf: bytes) -> tuple[int, int, int] | None:
    """(type, width, height) of a discrete size; for stepwise, the largest size."""
    _i, _p, kind, a, b, c, d, e, _f = FRMSIZE.unpack(buf)
    if kind == V4L2_FRMSIZE_TYPE_DISCRETE:
        return kind, a, b
    return kind, b, e  # stepwise: min_w, max_w, step_w, min_h, max_h, step_h


def pack_frmival(index: int, pixfmt: int, width: int, height: int) -> bytearray:
    return bytearray(FRMIVAL.pack(index, pixfmt, width, height, 0, 0, 0, 0, 0, 0, 0))


def parse_frmival(buf: bytes) -> float | None:
    """Frames per second of a discrete interval (None for stepwise ranges)."""
    _i, _p, _w, _h, kind, num, den, *_rest = FRMIVAL.unpack(buf)
    if kind != V4L2_FRMIVAL_TYPE_DISCRETE or num == 0:
        return None
    return den / num
