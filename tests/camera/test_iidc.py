"""IIDC: the libdc1394 binding (real library, no camera here), mode tables, frame unpacking.

libdc1394 is a system package (Debian libdc1394-25, headers in libdc1394-dev); CI installs
both. Without them these tests fail and say so, because the binding is then untested.
"""

from __future__ import annotations

import ctypes
import re
from pathlib import Path

import cv2
import numpy as np
import pytest

from hal.camera import CameraNotFound, MissingLibrary, SpecError, open_camera
from hal.camera.convert import to_bgr
from hal.camera.iidc import binding as b
from hal.camera.iidc import modes as m
from hal.camera.iidc.backend import list_cameras
from hal.camera.iidc.unpack import UnpackError, encoding_of, unpack
from topics.messages import PixelEncoding as E

HEADERS = Path("/usr/include/dc1394")


def _enum(header: str, first: str) -> dict[str, int]:
    """Names -> values of the C enum that starts with `first` in a libdc1394 header."""
    text = (HEADERS / header).read_text()
    body = text[text.index(first):]
    body = body[: body.index("}")]
    out: dict[str, int] = {}
    value = -1
    for item in body.split(","):
        item = item.split("/*")[0].strip()
        if not item:
            continue
        name, _, explicit = item.partition("=")
        value = int(explicit) if explicit.strip() else value + 1
        out[name.strip()] = value
    return out


def test_binding_loads_and_reports_no_camera() -> None:
    lib = b.load()
    assert isinstance(lib, ctypes.CDLL)
    with b.Context() as ctx:
        assert ctx.enumerate() == []  # no firewire camera on this machine
    with pytest.raises(CameraNotFound) as err:
        open_camera("iidc:?mode=640x480_YUV422&fps=15")
    assert "found no IIDC camera" in str(err.value) and "iidc:?mode=640x480_YUV422&fps=15" in str(err.value)
    assert list_cameras() == []


def test_missing_library_says_how_to_install() -> None:
    with pytest.raises(MissingLibrary, match="apt-get install libdc1394-25"):
        b.open_library(("libdc1394-not-here.so.99",))


def test_struct_layouts_match_the_headers() -> None:
    # Offsets compiled from <dc1394/video.h> and camera.h on x86-64 (gcc, 2.2.6).
    assert ctypes.sizeof(b.CameraId) == 16
    assert ctypes.sizeof(b.VideoFrame) == 120
    frame = b.VideoFrame
    assert (frame.stride.offset, frame.timestamp.offset, frame.frames_behind.offset) == (40, 72, 80)
    assert frame.allocated_image_bytes.offset == 104
    assert (b.CameraStruct.vendor.offset, b.CameraStruct.model.offset) == (144, 152)
    # And the fields come in the header's order.
    text = (HEADERS / "video.h").read_text()
    body = text[text.index("typedef struct __dc1394_video_frame"):text.index("} dc1394video_frame_t;")]
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    names = re.findall(r"(\w+)\s*(?:\[\d\])?\s*;", body)
    assert names == [f[0] for f in b.VideoFrame._fields_]


def test_mode_tables_match_the_headers() -> None:
    modes = _enum("types.h", "DC1394_VIDEO_MODE_160x120_YUV444")
    for name, code in modes.items():
        short = name.removeprefix("DC1394_VIDEO_MODE_")
        if re.fullmatch(r"\d+x\d+_\w+", short):
            assert m.VIDEO_MODES[code].name == short
    assert len(m.VIDEO_MODES) == 23
    rates = _enum("video.h", "DC1394_FRAMERATE_1_875")
    for name, code in rates.items():
        assert m.FRAMERATES[code] == float(name.removeprefix("DC1394_FRAMERATE_").replace("_", "."))
    codings = _enum("types.h", "DC1394_COLOR_CODING_MONO8")
    assert codings["DC1394_COLOR_CODING_YUV422"] == m.YUV422 and codings["DC1394_COLOR_CODING_RAW16"] == m.RAW16
    assert _enum("types.h", "DC1394_BYTE_ORDER_UYVY")["DC1394_BYTE_ORDER_YUYV"] == m.BYTE_ORDER_YUYV


def test_dexters_mode_by_name() -> None:
    mode = m.parse_mode("640x480_yuv422")
    assert (mode.code, mode.width, mode.height, mode.coding) == (67, 640, 480, m.YUV422)
    assert m.framerate_code(15) == 35
    assert m.mode_name(88) == "FORMAT7_0" and m.mode_name(87) == "EXIF"
    with pytest.raises(ValueError, match="known: 160x120_YUV444"):
        m.parse_mode("640x480_RGB24")
    with pytest.raises(ValueError, match="1.875, 3.75"):
        m.framerate_code(25)


def test_spec_errors() -> None:
    with pytest.raises(SpecError, match="hexadecimal"):
        open_camera("iidc:camera1")
    with pytest.raises(SpecError, match="fps=25.*no 25 fps"):
        open_camera("iidc:?fps=25")
    with pytest.raises(SpecError, match="mode=640x480_MONO16"):
        open_camera("iidc:?mode=640x480_MONO16")


def _uyvy_buffer(w: int, h: int, stride: int) -> tuple[bytes, np.ndarray]:
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (h, w, 2), dtype=np.uint8)
    rows = np.zeros((h, stride), np.uint8)
    rows[:, : w * 2] = img.reshape(h, w * 2)
    rows[:, w * 2 :] = 0xEE  # padding the unpacker must leave out
    return rows.tobytes(), img


def test_unpack_yuv422_with_row_padding() -> None:
    buf, img = _uyvy_buffer(640, 480, 640 * 2 + 64)
    out, enc = unpack(buf, 640, 480, m.YUV422, stride=640 * 2 + 64)
    assert enc is E.UYVY and np.array_equal(out, img)
    assert np.array_equal(to_bgr(out, enc), cv2.cvtColor(img, cv2.COLOR_YUV2BGR_UYVY))
    _out, enc2 = unpack(buf, 640, 480, m.YUV422, 640 * 2 + 64, m.BYTE_ORDER_YUYV)
    assert enc2 is E.YUYV


def test_unpack_owns_its_pixels() -> None:
    raw = bytearray(_uyvy_buffer(8, 2, 16)[0])
    out, _ = unpack(raw, 8, 2, m.YUV422)
    before = out.copy()
    raw[:] = b"\0" * len(raw)  # the DMA buffer is reused by the next frame
    assert np.array_equal(out, before)


def test_unpack_yuv411_widens_chroma() -> None:
    # One group: U Y0 Y1 V Y2 Y3 -> U Y0 V Y1 U Y2 V Y3
    buf = bytes([10, 1, 2, 20, 3, 4])
    out, enc = unpack(buf, 4, 1, m.YUV411)
    assert enc is E.UYVY
    assert out.reshape(-1).tolist() == [10, 1, 20, 2, 10, 3, 20, 4]


def test_unpack_rgb8_and_mono8() -> None:
    rgb = np.array([[[255, 0, 0], [0, 255, 0]]], np.uint8)
    out, enc = unpack(rgb.tobytes(), 2, 1, m.RGB8)
    assert enc is E.BGR8 and out.tolist() == [[[0, 0, 255], [0, 255, 0]]]
    mono, enc = unpack(bytes(range(6)), 3, 2, m.MONO8)
    assert enc is E.MONO8 and mono.tolist() == [[0, 1, 2], [3, 4, 5]]


def test_unpack_errors() -> None:
    with pytest.raises(UnpackError, match="short"):
        unpack(b"\0" * 100, 640, 480, m.YUV422)
    with pytest.raises(UnpackError, match="MONO16 is not supported"):
        unpack(b"\0" * 100, 4, 4, m.MONO16)
    with pytest.raises(UnpackError, match="stride"):
        unpack(b"\0" * 100, 8, 2, m.YUV422, stride=4)
    with pytest.raises(UnpackError, match="multiple of 4"):
        unpack(b"\0" * 100, 6, 2, m.YUV411)
    assert encoding_of(m.YUV411) is E.UYVY
