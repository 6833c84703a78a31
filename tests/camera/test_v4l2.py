"""V4L2: format negotiation, ioctl struct codecs, and the backend's error paths.

There is no /dev/video* here (and no v4l2loopback), so nothing reads a real device: the
error paths use real files, /dev/null and real pseudo-terminals, which are character devices
that are not V4L2 devices.
"""

from __future__ import annotations

import glob
import os
import struct
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from hal.camera import CameraError, CameraNotFound, SpecError, open_camera
from hal.camera.pacing import StampSequencer
from hal.camera.v4l2 import ioctl as io
from hal.camera.v4l2.negotiate import VideoFormat, fourcc_to_int, fourcc_to_str, negotiate
from hal.camera.v4l2.query import device_index, list_devices
from hal.camera.v4l2.timing import manual_exposure_us, raw_to_image
from topics.messages import PixelEncoding as E

MS = 1_000_000


@pytest.fixture
def pty_path() -> Iterator[str]:
    master, slave = os.openpty()
    try:
        yield os.ttyname(slave)
    finally:
        os.close(slave)
        os.close(master)


# ---- negotiation ---------------------------------------------------------------------------
def test_granted_as_asked() -> None:
    d = negotiate(VideoFormat("YUYV", 640, 480, 15.0), VideoFormat("YUYV", 640, 480, 15.0))
    assert d.ok and d.encoding is E.YUYV and d.warnings == []


def test_ntsc_style_rate_is_accepted_quietly() -> None:
    d = negotiate(VideoFormat("YUYV", 640, 480, 15.0), VideoFormat("YUYV", 640, 480, 15000 / 1001))
    assert d.ok and d.warnings == []


def test_other_rate_warns_and_unknown_rate_warns() -> None:
    d = negotiate(VideoFormat("YUYV", 640, 480, 15.0), VideoFormat("YUYV", 640, 480, 30.0))
    assert d.ok and d.warnings == ["15 fps asked; the driver gave 30 fps"]
    d = negotiate(VideoFormat(fps=15.0), VideoFormat("MJPG", 1280, 720, 0.0))
    assert d.ok and d.encoding is E.BGR8 and "does not report" in d.warnings[0]


def test_other_size_is_an_error() -> None:
    d = negotiate(VideoFormat("YUYV", 640, 480, 15.0), VideoFormat("YUYV", 1280, 720, 15.0))
    assert not d.ok and d.error == "size 640x480 was asked but the driver gave 1280x720"
    d = negotiate(VideoFormat(width=800), VideoFormat("YUYV", 640, 480, 15.0))
    assert not d.ok and "800x480" in (d.error or "")


def test_other_format_and_unsupported_format_are_errors() -> None:
    d = negotiate(VideoFormat("YUYV", 640, 480), VideoFormat("MJPG", 640, 480, 30.0))
    assert not d.ok and d.error == "format YUYV was asked but the driver gave MJPG"
    d = negotiate(VideoFormat(None, 640, 480), VideoFormat("H264", 640, 480, 30.0))
    assert not d.ok and "H264 is not supported" in (d.error or "") and "YUYV" in (d.error or "")


def test_fourcc_codes() -> None:
    assert fourcc_to_int("YUYV") == 0x56595559
    assert fourcc_to_str(float(0x56595559)) == "YUYV"
    with pytest.raises(ValueError):
        fourcc_to_int("YUY")


# ---- ioctl structs ---------------------------------------------------------------------------
def test_ioctl_numbers_match_videodev2() -> None:
    assert io.VIDIOC_QUERYCAP == 0x80685600
    assert io.VIDIOC_ENUM_FMT == 0xC0405602
    assert io.VIDIOC_ENUM_FRAMESIZES == 0xC02C564A
    assert io.VIDIOC_ENUM_FRAMEINTERVALS == 0xC034564B


def test_parse_capability_uses_device_caps() -> None:
    buf = struct.pack("=16s32s32sIII12x", b"uvcvideo", b"DFK 21AU04", b"usb-0000:00:14.0-1",
                      0x60000, 0x84A00001, 0x04200001)
    cap = io.parse_capability(buf)
    assert (cap.driver, cap.card, cap.bus_info) == ("uvcvideo", "DFK 21AU04", "usb-0000:00:14.0-1")
    assert cap.can_capture
    meta = io.parse_capability(struct.pack("=16s32s32sIII12x", b"uvcvideo", b"x", b"y", 0, 0x84A00001, 0x04800000))
    assert not meta.can_capture  # the UVC metadata node beside the capture node


def test_parse_enum_structs() -> None:
    fmt = struct.pack("=III32sII12x", 0, 1, 0, b"YUYV 4:2:2", 0x56595559, 0)
    assert io.parse_fmtdesc(fmt) == ("YUYV", "YUYV 4:2:2")
    size = struct.pack("=III6I8x", 0, 0x56595559, 1, 640, 480, 0, 0, 0, 0)
    assert io.parse_frmsize(size) == (1, 640, 480)
    step = struct.pack("=III6I8x", 0, 0x56595559, 3, 16, 1920, 8, 16, 1080, 8)
    assert io.parse_frmsize(step) == (3, 1920, 1080)
    ival = struct.pack("=IIIII6I8x", 0, 0x56595559, 640, 480, 1, 1, 15, 0, 0, 0, 0)
    assert io.parse_frmival(ival) == 15.0
    assert len(io.pack_frmival(0, 1, 2, 3)) == io.FRMIVAL.size


# ---- backend error paths ---------------------------------------------------------------------
def test_no_device(tmp_path: Path) -> None:
    with pytest.raises(CameraNotFound) as err:
        open_camera(f"v4l2:{tmp_path}/video7?width=640")
    assert "no such device" in str(err.value) and "dexlaunch camera list" in str(err.value)


def test_regular_file_is_not_a_device(tmp_path: Path) -> None:
    f = tmp_path / "video0"
    f.write_bytes(b"")
    with pytest.raises(CameraError, match="not a device"):
        open_camera(f"v4l2:{f}")


@pytest.mark.parametrize("which", ["pty", "/dev/null"])
def test_character_device_that_is_not_v4l2(which: str, pty_path: str) -> None:
    path = pty_path if which == "pty" else which
    with pytest.raises(CameraError) as err:
        open_camera(f"v4l2:{path}?fps=15")
    assert f"{path} is not a V4L2 device" in str(err.value) and "VIDIOC_QUERYCAP" in str(err.value)
    assert f"v4l2:{path}?fps=15" in str(err.value)


def test_unsupported_mode_in_the_spec() -> None:
    with pytest.raises(SpecError, match="format='H264'.*YUYV"):
        open_camera("v4l2:/dev/video0?format=H264")
    with pytest.raises(SpecError, match="width='0'"):
        open_camera("v4l2:/dev/video0?width=0")


def test_device_index_follows_links(tmp_path: Path) -> None:
    assert device_index("/dev/video3") == 3
    link = tmp_path / "usb-cam-video-index0"
    link.symlink_to("/dev/video12")
    assert device_index(str(link)) == 12
    with pytest.raises(CameraError, match="not a V4L2 device node"):
        device_index("/dev/null")


def test_list_devices_skips_what_is_not_a_camera(tmp_path: Path, pty_path: str) -> None:
    (tmp_path / "video0").symlink_to(pty_path)
    found, skipped = list_devices(str(tmp_path / "video*"))
    assert found == [] and len(skipped) == 1 and "not a V4L2 device" in skipped[0]
    assert list_devices(str(tmp_path / "nothing*")) == ([], [])
    # On this machine: whatever /dev/video* holds is either listed or explained.
    f, s = list_devices()
    assert len(f) + len(s) == len(glob.glob("/dev/video*"))


# ---- pure helpers ------------------------------------------------------------------------------
def test_sequencer_counts_drops_from_timestamp_gaps() -> None:
    p = round(1e9 / 15)
    seq = StampSequencer(p)
    stamps = [0, p, 2 * p + 3 * MS, 5 * p, 6 * p - 4 * MS]
    assert [seq.feed(s) for s in stamps] == [(0, 0), (1, 0), (2, 0), (5, 2), (6, 0)]
    blind = StampSequencer(0)
    assert [blind.feed(s)[0] for s in (0, 10**9, 5 * 10**9)] == [0, 1, 2]


def test_raw_buffers_take_the_frame_shape() -> None:
    raw = np.arange(4 * 6 * 2, dtype=np.uint8).reshape(1, -1)
    img = raw_to_image(raw, 6, 4, E.YUYV)
    assert img.shape == (4, 6, 2) and img[1, 0, 0] == 12
    padded = np.zeros(4 * 6 * 2 + 100, np.uint8)
    assert raw_to_image(padded, 6, 4, E.YUYV).shape == (4, 6, 2)
    assert raw_to_image(np.zeros((4, 6), np.uint8), 6, 4, E.MONO8).shape == (4, 6)
    with pytest.raises(ValueError, match="short"):
        raw_to_image(np.zeros(10, np.uint8), 6, 4, E.YUYV)


def test_exposure_is_known_only_under_manual_exposure() -> None:
    assert manual_exposure_us(1, 156) == 15600.0  # 100 us units
    assert manual_exposure_us(3, 156) is None  # aperture priority: auto
    assert manual_exposure_us(1, 0) is None
