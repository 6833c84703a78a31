"""Find V4L2 capture devices and their formats, sizes and rates (VIDIOC_QUERYCAP/ENUM_*)."""

from __future__ import annotations

import errno
import fcntl
import glob
import os
import re
import stat
from dataclasses import dataclass, field

from hal.camera.errors import CameraError, CameraNotFound
from hal.camera.v4l2 import ioctl as io


@dataclass
class Mode:
    fourcc: str
    description: str
    sizes: dict[tuple[int, int], list[float]] = field(default_factory=dict)  # (w, h) -> fps


@dataclass
class Device:
    path: str
    card: str
    driver: str
    bus_info: str
    modes: list[Mode] = field(default_factory=list)


def device_index(path: str) -> int:
    """N of /dev/videoN (after following symlinks such as /dev/v4l/by-id/...)."""
    real = os.path.realpath(path)
    m = re.fullmatch(r"/dev/video(\d+)", real)
    if not m:
        raise CameraError(f"{path} is not a V4L2 device node (expected /dev/videoN)")
    return int(m.group(1))


def _ioctl(fd: int, request: int, buf: bytearray) -> bool:
    """True if it worked, False at the end of an enumeration (EINVAL)."""
    try:
        fcntl.ioctl(fd, request, buf)
    except OSError as exc:
        if exc.errno == errno.EINVAL:
            return False
        raise
    return True


def open_device(path: str) -> int:
    """A file descriptor on a V4L2 node, or an error that says what is wrong with `path`."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise CameraNotFound(f"no such device {path}; `dexlaunch camera list` shows the cameras found") from None
    if not stat.S_ISCHR(st.st_mode):
        raise CameraError(f"{path} is not a device (not a character special file)")
    try:
        return os.open(path, os.O_RDWR | os.O_NONBLOCK)
    except PermissionError:
        raise CameraError(f"no permission to open {path}; add this user to the 'video' group") from None
    except OSError as exc:
        raise CameraNotFound(f"cannot open {path}: {exc.strerror}") from None


def query_capability(fd: int, path: str) -> io.Capability:
    buf = bytearray(io.CAP_FMT.size)
    try:
        fcntl.ioctl(fd, io.VIDIOC_QUERYCAP, buf)
    except OSError as exc:
        if exc.errno in (errno.ENOTTY, errno.EINVAL):
            raise CameraError(f"{path} is not a V4L2 device (VIDIOC_QUERYCAP: {exc.strerror})") from None
        raise CameraError(f"{path}: VIDIOC_QUERYCAP failed: {exc.strerror}") from None
    return io.parse_capability(bytes(buf))


def enumerate_modes(fd: int) -> list[Mode]:
    modes: list[Mode] = []
    for i in range(64):
        buf = io.pack_fmtdesc(i)
        if not _ioctl(fd, io.VIDIOC_ENUM_FMT, buf):
            break
        fourcc, desc = io.parse_fmtdesc(bytes(buf))
        mode = Mode(fourcc, desc)
        pixfmt = int.from_bytes(fourcc.ljust(4).encode("latin-1"), "little")
        for j in range(64):
            sbuf = io.pack_frmsize(j, pixfmt)
            if not _ioctl(fd, io.VIDIOC_ENUM_FRAMESIZES, sbuf):
                break
            size = io.parse_frmsize(bytes(sbuf))
            if size is None:
                break
            kind, w, h = size
            rates: list[float] = []
            for k in range(32):
                ibuf = io.pack_frmival(k, pixfmt, w, h)
                if not _ioctl(fd, io.VIDIOC_ENUM_FRAMEINTERVALS, ibuf):
                    break
                fps = io.parse_frmival(bytes(ibuf))
                if fps is None:
                    break
                rates.append(round(fps, 3))
            mode.sizes[(w, h)] = rates
            if kind != io.V4L2_FRMSIZE_TYPE_DISCRETE:
                break  # a stepwise range is reported once, by its largest size
        modes.append(mode)
    return modes


def describe(path: str) -> Device:
    """Card, driver and capture modes of one device; CameraError if it is not a capture node."""
    fd = open_device(path)
    try:
        cap = query_capability(fd, path)
        if not cap.can_capture:
            raise CameraError(f"{path} ({cap.card}) is not a video capture node")
        return Device(path, cap.card, cap.driver, cap.bus_info, enumerate_modes(fd))
    finally:
        os.close(fd)


def list_devices(pattern: str = "/dev/video*") -> tuple[list[Device], list[str]]:
    """Capture devices found, and one line for each node that was skipped and why."""
    found: list[Device] = []
    skipped: list[str] = []
    for path in sorted(glob.glob(pattern), key=lambda p: (len(p), p)):
        try:
            found.append(describe(path))
        except CameraError as exc:
            skipped.append(str(exc))
    return found, skipped
