"""`file:PATH?fps=15&loop=1`: a video file through OpenCV (FFMPEG) as a camera.

Timing: `fps=` if given, else the sidecar PATH.timestamps.csv (hal.camera.files.timestamps),
else the container's frame rate. Frames come out as BGR, as OpenCV decodes them.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from hal.camera.errors import CameraDisconnected, CameraNotFound, TruncatedRecording
from hal.camera.files.common import FPS_MAX, FPS_MIN, PARAMS
from hal.camera.files.playback import PlaybackCamera
from hal.camera.files.timeline import Timeline
from hal.camera.files.timestamps import TimestampFileError, read_timestamps, sidecar_for_video
from hal.camera.registry import register_backend
from hal.camera.spec import CameraSpec


def _open_capture(path: Path, spec: CameraSpec) -> cv2.VideoCapture:
    # Not decodable may mean not decodable yet (a file still being written, or being replaced):
    # CameraNotFound, so the node retries it with back-off instead of giving up.
    cap = cv2.VideoCapture(str(path), cv2.CAP_FFMPEG)
    if not cap.isOpened():
        raise CameraNotFound(f"camera {spec.text}: OpenCV (FFMPEG) cannot decode {path}")
    return cap


class VideoFileCamera(PlaybackCamera):
    def __init__(self, spec: CameraSpec) -> None:
        opts = spec.take(PARAMS)
        if not spec.target:
            raise spec.error("file:", "no path; expected file:PATH, e.g. file:drive.avi?fps=15")
        self.path = Path(spec.target).expanduser()
        if not self.path.is_file():
            raise CameraNotFound(f"camera {spec.text}: no such file {self.path}")
        self.cap = _open_capture(self.path, spec)
        n = int(self.cap.get(cv2.CAP_PROP_FRAME_COUNT))
        if n <= 0:
            self.cap.release()
            raise CameraNotFound(f"camera {spec.text}: {self.path} reports no frames")
        rows = read_timestamps(sidecar_for_video(self.path))
        if rows is not None and len(rows) != n:
            self.cap.release()
            raise TimestampFileError(  # the sidecar does not fit its video: bad input
                f"camera {spec.text}: {sidecar_for_video(self.path)} has {len(rows)} rows "
                f"but {self.path} has {n} frames"
            )
        fps = opts["fps"]
        if fps is None and rows is None:
            fps = float(self.cap.get(cv2.CAP_PROP_FPS))
            if not (math.isfinite(fps) and FPS_MIN <= fps <= FPS_MAX):
                fps = None  # the container says nothing usable (0, NaN, ...)
            if fps is None:
                self.cap.release()
                raise spec.error("fps", f"{self.path} has no frame rate and no sidecar; add ?fps=")
        super().__init__(spec, Timeline(n, fps, rows), opts["loop"], opts["pace"], opts["stamps"])
        self.info.width = int(self.cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        self.info.height = int(self.cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        self.info.description = f"video file {self.path} ({n} frames)"

    def _load(self, index: int) -> np.ndarray:
        ok, img = self.cap.read()
        if not ok or img is None:
            if not self.path.is_file():
                raise CameraDisconnected(f"camera {self.spec.text}: {self.path} disappeared")
            probe = cv2.VideoCapture(str(self.path), cv2.CAP_FFMPEG)
            readable = probe.isOpened()
            probe.release()
            if not readable:  # replaced by something that is not (yet) a video: reopen later
                raise CameraDisconnected(f"camera {self.spec.text}: OpenCV (FFMPEG) cannot "
                                         f"decode {self.path} any more")
            # A container that promises more frames than its data holds: a file cut short.
            reason = f"cannot decode frame {index}"
            raise TruncatedRecording(f"camera {self.spec.text}: {reason} of {self.path}", index, reason)
        return img

    def _rewind(self) -> None:
        # Reopening is more reliable than seeking to 0 across containers.
        self.cap.release()
        if not self.path.is_file():
            raise CameraDisconnected(f"camera {self.spec.text}: {self.path} disappeared")
        self.cap = _open_capture(self.path, self.spec)

    def close(self) -> None:
        super().close()
        self.cap.release()


register_backend("file", VideoFileCamera)
