"""`v4l2:/dev/video0?width=640&height=480&fps=15&format=YUYV` through OpenCV CAP_V4L2.

Opening checks the node with VIDIOC_QUERYCAP first (so "no device", "not a V4L2 device" and
"no permission" are told apart), asks OpenCV for the format, reads back what the driver
granted and decides with the pure `negotiate`. Frames carry the driver's buffer timestamp
(CAP_PROP_POS_MSEC, CLOCK_MONOTONIC) moved to wall-clock time. OpenCV does not expose the
driver's buffer sequence number, so frames are numbered from the timestamps: a gap of n
periods between two buffers counts n - 1 dropped frames (`hal.camera.pacing.StampSequencer`). The
exposure is reported only under manual exposure (read once at open).
"""

from __future__ import annotations

import os
import time

import cv2
import numpy as np

from hal.camera.base import CameraInfo
from hal.camera.errors import CameraDisconnected, CameraError, UnsupportedMode
from hal.camera.frame import Frame
from hal.camera.pacing import StampSequencer
from hal.camera.registry import register_backend
from hal.camera.spec import CameraSpec, choice, positive_float, positive_int
from hal.camera.v4l2 import query
from hal.camera.v4l2.negotiate import (
    FOURCC_ENCODING,
    VideoFormat,
    fourcc_to_int,
    fourcc_to_str,
    negotiate,
)
from hal.camera.v4l2.timing import manual_exposure_us, raw_to_image

PARAMS = {
    "width": positive_int(),
    "height": positive_int(),
    "fps": positive_float(),
    "format": choice(tuple(FOURCC_ENCODING), None, upper=True),
    "buffers": positive_int(2),  # driver queue; short, so a slow reader gets fresh frames
}


def _modes_hint(path: str) -> str:
    try:
        dev = query.describe(path)
    except CameraError:
        return ""
    parts = [f"{m.fourcc} " + " ".join(f"{w}x{h}" for w, h in m.sizes) for m in dev.modes]
    return "; it offers: " + "; ".join(parts) if parts else ""


class V4L2Camera:
    def __init__(self, spec: CameraSpec) -> None:
        opts = spec.take(PARAMS)
        self.spec = spec
        path = spec.target or "/dev/video0"
        self.path = path
        try:
            fd = query.open_device(path)
            try:
                cap_info = query.query_capability(fd, path)
            finally:
                os.close(fd)
        except CameraError as exc:
            raise type(exc)(f"camera {spec.text}: {exc}") from None
        if not cap_info.can_capture:
            raise CameraError(f"camera {spec.text}: {path} ({cap_info.card}) is not a video capture node")
        try:
            index = query.device_index(path)
        except CameraError as exc:
            raise CameraError(f"camera {spec.text}: {exc}") from None
        self.cap = cv2.VideoCapture(index, cv2.CAP_V4L2)
        if not self.cap.isOpened():
            raise CameraError(f"camera {spec.text}: OpenCV's V4L2 backend cannot open {path}")
        asked = VideoFormat(opts["format"], opts["width"], opts["height"], opts["fps"])
        self._apply(asked, opts["buffers"])
        granted = VideoFormat(
            fourcc_to_str(int(self.cap.get(cv2.CAP_PROP_FOURCC))),
            int(self.cap.get(cv2.CAP_PROP_FRAME_WIDTH)),
            int(self.cap.get(cv2.CAP_PROP_FRAME_HEIGHT)),
            float(self.cap.get(cv2.CAP_PROP_FPS)),
        )
        decision = negotiate(asked, granted)
        if not decision.ok or decision.encoding is None:
            self.cap.release()
            raise UnsupportedMode(f"camera {spec.text}: {decision.error}{_modes_hint(path)}")
        self.encoding = decision.encoding
        w, h = int(granted.width or 0), int(granted.height or 0)
        fps = granted.fps or opts["fps"] or 0.0
        self.info = CameraInfo(w, h, fps, self.encoding, f"{cap_info.card} at {path} ({granted.fourcc})",
                               decision.warnings)
        self.sequencer = StampSequencer(round(1e9 / fps) if fps else 0)
        self.dropped = 0
        self.exposure_us = manual_exposure_us(self.cap.get(cv2.CAP_PROP_AUTO_EXPOSURE),
                                              self.cap.get(cv2.CAP_PROP_EXPOSURE))

    def _apply(self, asked: VideoFormat, buffers: int) -> None:
        c = self.cap
        if asked.fourcc:
            c.set(cv2.CAP_PROP_FOURCC, fourcc_to_int(asked.fourcc))
        if asked.width:
            c.set(cv2.CAP_PROP_FRAME_WIDTH, asked.width)
        if asked.height:
            c.set(cv2.CAP_PROP_FRAME_HEIGHT, asked.height)
        if asked.fps:
            c.set(cv2.CAP_PROP_FPS, asked.fps)
        c.set(cv2.CAP_PROP_BUFFERSIZE, buffers)
        # Raw YUV stays raw (half the bytes of BGR); MJPG, asked or the driver's default, is
        # decoded by OpenCV.
        granted = fourcc_to_str(int(c.get(cv2.CAP_PROP_FOURCC)))
        c.set(cv2.CAP_PROP_CONVERT_RGB, 1 if granted == "MJPG" else 0)

    def read(self, timeout_s: float = 1.0) -> Frame:
        ok, raw = self.cap.read()
        if not ok or raw is None:
            gone = not os.path.exists(self.path)
            raise CameraDisconnected(f"camera {self.spec.text}: {'device removed' if gone else 'read failed'}")
        mono_ns = int(round(self.cap.get(cv2.CAP_PROP_POS_MSEC) * 1e6))
        now_mono, now_wall = time.monotonic_ns(), time.time_ns()
        if mono_ns <= 0:
            mono_ns = now_mono  # the driver gave no timestamp; the read time is the best left
        try:
            img = raw_to_image(np.asarray(raw), self.info.width, self.info.height, self.encoding)
        except ValueError as exc:
            raise CameraDisconnected(f"camera {self.spec.text}: bad buffer: {exc}") from None
        seq, gap = self.sequencer.feed(mono_ns)
        self.dropped += gap
        return Frame(img, self.encoding, mono_ns + (now_wall - now_mono), seq, self.exposure_us)

    def close(self) -> None:
        self.cap.release()


def open_v4l2(spec: CameraSpec) -> V4L2Camera:
    return V4L2Camera(spec)


register_backend("v4l2", open_v4l2)
