"""A small ctypes binding of libdc1394 v2 (Debian `libdc1394-25`), only what capture needs.

OpenCV's wheels have no dc1394 backend (notes/opencv.md), so IIDC cameras are driven here.
Struct layouts follow <dc1394/camera.h>, <dc1394/video.h> and <dc1394/types.h> of 2.2.x.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import threading
from ctypes import (
    POINTER,
    Structure,
    byref,
    c_char_p,
    c_float,
    c_int,
    c_uint16,
    c_uint32,
    c_uint64,
    c_void_p,
)

from hal.camera.errors import CameraError, MissingLibrary

INSTALL_HINT = "install it with `apt-get install libdc1394-25` (Debian/Ubuntu)"
LIB_NAMES = ("libdc1394.so.25", "libdc1394.so.22", "libdc1394.so")

SUCCESS = 0
CAPTURE_POLICY_WAIT, CAPTURE_POLICY_POLL = 672, 673
CAPTURE_FLAGS_DEFAULT = 0x4
ISO_SPEED_400 = 2
ON, OFF = 1, 0
FEATURE_SHUTTER = 423
FEATURE_MODE_AUTO = 737
VIDEO_MODE_NUM, FRAMERATE_NUM = 32, 8


class CameraId(Structure):
    _fields_ = [("unit", c_uint16), ("guid", c_uint64)]


class CameraList(Structure):
    _fields_ = [("num", c_uint32), ("ids", POINTER(CameraId))]


class CameraStruct(Structure):
    """The public head of dc1394camera_t (up to the fields read here)."""

    _fields_ = [
        ("guid", c_uint64), ("unit", c_int), ("unit_spec_ID", c_uint32),
        ("unit_sw_version", c_uint32), ("unit_sub_sw_version", c_uint32),
        ("command_registers_base", c_uint32), ("unit_directory", c_uint32),
        ("unit_dependent_directory", c_uint32), ("advanced_features_csr", c_uint64),
        ("PIO_control_csr", c_uint64), ("SIO_control_csr", c_uint64),
        ("strobe_control_csr", c_uint64), ("format7_csr", c_uint64 * 8),
        ("iidc_version", c_int), ("vendor", c_char_p), ("model", c_char_p),
    ]


class VideoModes(Structure):
    _fields_ = [("num", c_uint32), ("modes", c_int * VIDEO_MODE_NUM)]


class Framerates(Structure):
    _fields_ = [("num", c_uint32), ("framerates", c_int * FRAMERATE_NUM)]


class VideoFrame(Structure):
    """dc1394video_frame_t."""

    _fields_ = [
        ("image", POINTER(ctypes.c_ubyte)), ("size", c_uint32 * 2), ("position", c_uint32 * 2),
        ("color_coding", c_int), ("color_filter", c_int), ("yuv_byte_order", c_uint32),
        ("data_depth", c_uint32), ("stride", c_uint32), ("video_mode", c_int),
        ("total_bytes", c_uint64), ("image_bytes", c_uint32), ("padding_bytes", c_uint32),
        ("packet_size", c_uint32), ("packets_per_frame", c_uint32), ("timestamp", c_uint64),
        ("frames_behind", c_uint32), ("camera", c_void_p), ("id", c_uint32),
        ("allocated_image_bytes", c_uint64), ("little_endian", c_int), ("data_in_padding", c_int),
    ]


_SIGNATURES: dict[str, tuple[object, list[object]]] = {
    "dc1394_new": (c_void_p, []),
    "dc1394_free": (None, [c_void_p]),
    "dc1394_camera_enumerate": (c_int, [c_void_p, POINTER(POINTER(CameraList))]),
    "dc1394_camera_free_list": (None, [POINTER(CameraList)]),
    "dc1394_camera_new_unit": (POINTER(CameraStruct), [c_void_p, c_uint64, c_int]),
    "dc1394_camera_free": (None, [POINTER(CameraStruct)]),
    "dc1394_video_get_supported_modes": (c_int, [POINTER(CameraStruct), POINTER(VideoModes)]),
    "dc1394_video_get_supported_framerates": (c_int, [POINTER(CameraStruct), c_int, POINTER(Framerates)]),
    "dc1394_video_set_iso_speed": (c_int, [POINTER(CameraStruct), c_int]),
    "dc1394_video_set_mode": (c_int, [POINTER(CameraStruct), c_int]),
    "dc1394_video_set_framerate": (c_int, [POINTER(CameraStruct), c_int]),
    "dc1394_video_set_transmission": (c_int, [POINTER(CameraStruct), c_int]),
    "dc1394_capture_setup": (c_int, [POINTER(CameraStruct), c_uint32, c_uint32]),
    "dc1394_capture_stop": (c_int, [POINTER(CameraStruct)]),
    "dc1394_capture_get_fileno": (c_int, [POINTER(CameraStruct)]),
    "dc1394_capture_dequeue": (c_int, [POINTER(CameraStruct), c_int, POINTER(POINTER(VideoFrame))]),
    "dc1394_capture_enqueue": (c_int, [POINTER(CameraStruct), POINTER(VideoFrame)]),
    "dc1394_feature_get_absolute_value": (c_int, [POINTER(CameraStruct), c_int, POINTER(c_float)]),
    "dc1394_feature_get_mode": (c_int, [POINTER(CameraStruct), c_int, POINTER(c_int)]),
    "dc1394_error_get_string": (c_char_p, [c_int]),
}

_LIB: ctypes.CDLL | None = None
_LOCK = threading.Lock()


def open_library(names: tuple[str, ...] = LIB_NAMES) -> ctypes.CDLL:
    """The first of `names` that loads, with typed functions; MissingLibrary says what to do."""
    lib, name = None, ""
    for name in names:
        try:
            lib = ctypes.CDLL(name)
            break
        except OSError:
            continue
    if lib is None:
        raise MissingLibrary(f"IIDC cameras need libdc1394, which is not installed; {INSTALL_HINT}")
    for fname, (res, args) in _SIGNATURES.items():
        try:
            fn = getattr(lib, fname)
        except AttributeError:
            raise MissingLibrary(f"libdc1394 ({name}) has no {fname}: need version 2.2 or later; {INSTALL_HINT}") from None
        fn.restype, fn.argtypes = res, args
    return lib


def load() -> ctypes.CDLL:
    """The process's libdc1394, loaded once."""
    global _LIB
    with _LOCK:
        if _LIB is None:
            found = ctypes.util.find_library("dc1394")
            _LIB = open_library(LIB_NAMES + ((found,) if found else ()))
        return _LIB


def error_text(lib: ctypes.CDLL, err: int) -> str:
    raw = lib.dc1394_error_get_string(err)
    return raw.decode(errors="replace") if raw else f"error {err}"


def check(lib: ctypes.CDLL, err: int, what: str) -> None:
    if err != SUCCESS:
        raise CameraError(f"libdc1394 {what}: {error_text(lib, err)}")


class Context:
    """A dc1394_t: the library's handle on the firewire buses of this machine."""

    def __init__(self) -> None:
        self.lib = load()
        self.handle = self.lib.dc1394_new()
        if not self.handle:
            raise CameraError("libdc1394 could not start (no firewire support in this kernel?)")

    def enumerate(self) -> list[tuple[int, int]]:
        """(guid, unit) of every IIDC camera found; empty when there is none."""
        lst = POINTER(CameraList)()
        err = self.lib.dc1394_camera_enumerate(self.handle, byref(lst))
        check(self.lib, err, "camera enumeration")
        if not lst:
            return []
        try:
            return [(lst.contents.ids[i].guid, lst.contents.ids[i].unit) for i in range(lst.contents.num)]
        finally:
            self.lib.dc1394_camera_free_list(lst)

    def close(self) -> None:
        if self.handle:
            self.lib.dc1394_free(self.handle)
            self.handle = None

    def __enter__(self) -> Context:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
