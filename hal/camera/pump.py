"""The camera node's work without the runtime: open, read, convert, publish, reconnect.

Kept apart from hal.camera.node so the benchmark and tests can drive it directly, and so the
counting (dropped frames, late reads, reconnects) is visible in one place.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hal.camera.base import Camera
from hal.camera.convert import convert, out_shape
from hal.camera.errors import (
    CameraDisconnected,
    CameraError,
    CameraNotFound,
    EndOfStream,
    FrameNotDue,
)
from hal.camera.frame import Frame, to_message
from hal.camera.pacing import Decimator, LateReads, SequenceGaps
from hal.camera.registry import open_camera
from hal.camera.spec import CameraSpec, parse_spec
from topics.bus.wire import frame_buffer
from topics.messages import CameraFrame, PixelEncoding

log = logging.getLogger("hal.camera")

#: Devices whose `fps=` the node fills in from its own `fps`. A recording keeps its own timing
#: (spec fps=, else its sidecar, else the container rate) and is decimated to the node's rate.
FPS_SCHEMES = ("v4l2", "iidc")
RETRY_MIN_S, RETRY_MAX_S = 0.2, 2.0
YUV422 = (PixelEncoding.YUYV, PixelEncoding.UYVY)


@dataclass
class PumpStats:
    frames: int = 0  # frames read from the camera
    published: int = 0
    dropped: int = 0  # frames the device skipped (sequence gaps)
    late: int = 0  # reads more than half a period after their slot
    decimated: int = 0  # frames left out to hold the node's rate
    reconnects: int = 0  # times the camera came back after it was lost
    retries: int = 0  # failed attempts to open it
    bad: int = 0  # frames skipped because they cannot be decoded (a broken file in a folder)
    cropped: int = 0  # odd-width frames cut to an even width for YUV 4:2:2
    connected: bool = False
    finished: bool = False  # a recording ended
    last_error: str = ""
    last_bad: str = ""  # why the last bad frame was skipped

    def summary(self) -> str:
        state = "connected" if self.connected else ("finished" if self.finished else "waiting for camera")
        text = (f"{state}; frames {self.frames} published {self.published} dropped {self.dropped} "
                f"late {self.late} reconnects {self.reconnects} retries {self.retries} "
                f"bad {self.bad} cropped {self.cropped}")
        text += f"; last error: {self.last_error}" if self.last_error else ""
        return text + (f"; last bad frame: {self.last_bad}" if self.last_bad else "")


def with_fps(spec: CameraSpec, fps: float) -> CameraSpec:
    """The spec with `fps=` added when it has none and its scheme takes one."""
    if fps <= 0 or "fps" in spec.query or spec.scheme not in FPS_SCHEMES:
        return spec
    return CameraSpec(spec.scheme, spec.target, {**spec.query, "fps": f"{fps:g}"}, spec.text)


class CameraPump:
    """Publishes the frames of one camera; `run(stop)` is the body of the node's thread.

    Fatal errors (a bad spec, a missing library, an unsupported mode) end `run` with the
    exception; a camera that is missing or stops delivering is reopened with back-off.
    """

    def __init__(
        self, spec: str, camera_id: str, publish: Callable[[CameraFrame], None], *,
        calibration_id: str = "", encoding: PixelEncoding | str = PixelEncoding.YUYV,
        fps: float = 0.0, source: str = "", read_timeout_s: float = 1.0,
        reuse_buffer: bool = False,
    ) -> None:
        self.spec = with_fps(parse_spec(spec), fps)
        self.camera_id = camera_id
        self.calibration_id = calibration_id
        self.encoding = PixelEncoding(encoding)
        self.fps = fps
        self.publish = publish
        self.source = source or f"camera_{camera_id}"
        self.read_timeout_s = read_timeout_s
        self.stats = PumpStats()
        self.camera: Camera | None = None
        self._gaps = SequenceGaps()
        self._late: LateReads | None = None
        self._decimator: Decimator | None = None
        self.rate_warning = ""
        # One bytes-backed output array, converted into frame after frame: the bus copies such
        # pixels straight into shared memory, skipping its scratch copy (topics/bus/wire.py).
        # Only for a `publish` that has copied the pixels when it returns (Publisher.put): the
        # next frame overwrites the last message's data.
        self.reuse_buffer = reuse_buffer
        self._out: np.ndarray | None = None
        self._bad_seen = 0  # the open camera's bad_frames already counted
        self._crop_warned = False

    # ---- one camera session ------------------------------------------------------------------
    def open(self) -> Camera:
        cam = open_camera(self.spec)
        info = cam.info
        for w in info.warnings:
            log.warning("camera %s: %s", self.camera_id, w)
        rate = self.fps or info.fps
        self._late = LateReads(round(1e9 / rate) if rate else 0)
        self._decimator = None
        if self.fps and info.fps and info.fps > self.fps * 1.05:
            self._decimator = Decimator(round(1e9 / self.fps))
        self.rate_warning = ""
        if self.fps and info.fps and info.fps < self.fps * 0.95:
            self.rate_warning = f"camera gives {info.fps:g} fps, less than the {self.fps:g} asked"
        self._gaps.reset()
        self._bad_seen = 0
        self.camera = cam
        self.stats.connected = True
        return cam

    def step(self, cam: Camera) -> CameraFrame | None:
        """Read one frame and publish it (None when it was left out to hold the rate)."""
        frame = cam.read(self.read_timeout_s)
        arrival = time.monotonic_ns()
        self.stats.frames += 1
        gap = self._gaps.feed(frame.sequence)
        bad = self._count_bad(cam)
        self.stats.dropped += max(0, gap - bad)  # a skipped bad frame is no device drop
        if self._late is not None and self._late.feed(arrival, gap):
            self.stats.late += 1
        if self._decimator is not None and not self._decimator.keep(frame.stamp_ns):
            self.stats.decimated += 1
            return None
        if self.encoding in YUV422 and frame.encoding not in YUV422 and frame.width < 2:
            # Cropping a 1-pixel-wide frame to an even width leaves nothing to convert.
            self._bad(f"camera {self.camera_id}: a {frame.width}x{frame.height} frame (sequence "
                      f"{frame.sequence}) is too narrow for {self.encoding.value}")
            return None
        msg = self.message(frame)
        self.publish(msg)
        self.stats.published += 1
        return msg

    def _count_bad(self, cam: Camera) -> int:
        """Frames the camera skipped as undecodable since the last read (recordings only)."""
        total = getattr(cam, "bad_frames", 0)
        new, self._bad_seen = total - self._bad_seen, total
        if new > 0:
            self._bad(getattr(cam, "last_bad", ""), new)
        return max(0, new)

    def _bad(self, reason: str, n: int = 1) -> None:
        self.stats.bad += n
        if reason != self.stats.last_bad:
            log.warning("camera %s: %s; skipped", self.camera_id, reason)
        self.stats.last_bad = reason

    def _even_width(self, frame: Frame) -> None:
        """Cut an odd-width frame to an even width when the bus encoding is YUV 4:2:2, which
        pairs the pixels of a row (the height may be odd). Counted, and logged once."""
        if self.encoding not in YUV422 or frame.encoding in YUV422 or frame.width % 2 == 0:
            return
        if not self._crop_warned:
            log.warning("camera %s: frames are %dx%d; cropped to %dx%d for %s (YUV 4:2:2 needs "
                        "an even width)", self.camera_id, frame.width, frame.height,
                        frame.width - 1, frame.height, self.encoding.value)
            self._crop_warned = True
        frame.data = frame.data[:, : frame.width - 1]
        self.stats.cropped += 1

    def message(self, frame: Frame) -> CameraFrame:
        self._even_width(frame)
        out = self._out_buffer(frame.height, frame.width) if self.reuse_buffer else None
        frame.data = convert(frame.data, frame.encoding, self.encoding, out)
        frame.encoding = self.encoding
        return to_message(frame, self.camera_id, self.calibration_id, self.source)

    def _out_buffer(self, height: int, width: int) -> np.ndarray:
        shape = out_shape(height, width, self.encoding)
        if self._out is None or self._out.shape != shape:
            self._out = frame_buffer(shape)
        return self._out

    def close(self) -> None:
        if self.camera is not None:
            try:
                self.camera.close()
            finally:
                self.camera = None
                self.stats.connected = False

    # ---- the thread --------------------------------------------------------------------------
    def run(self, stop: threading.Event) -> None:
        backoff = RETRY_MIN_S
        lost = False
        try:
            while not stop.is_set():
                try:
                    cam = self.camera or self.open()
                    backoff = RETRY_MIN_S
                    if lost:
                        self.stats.reconnects += 1
                        lost = False
                    while not stop.is_set():
                        try:
                            self.step(cam)
                        except FrameNotDue:
                            continue  # a slow recording: same place, read again
                except EndOfStream as exc:
                    if self.camera is not None:
                        self._count_bad(self.camera)  # frames skipped on the way to the end
                    self.stats.finished = True
                    self.stats.last_error = str(exc)
                    return
                except (CameraNotFound, CameraDisconnected) as exc:
                    lost = lost or self.stats.frames > 0
                    self._lost(exc)
                    if stop.wait(backoff):
                        return
                    backoff = min(RETRY_MAX_S, backoff * 2)
                    self.stats.retries += 1
        finally:
            self.close()

    def _lost(self, exc: CameraError) -> None:
        if str(exc) != self.stats.last_error:
            log.warning("camera %s: %s; retrying", self.camera_id, exc)
        self.stats.last_error = str(exc)
        self.close()
