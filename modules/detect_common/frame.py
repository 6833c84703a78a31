"""Camera frames to BGR images. A small copy of hal.camera's conversion: modules never import hal."""

from __future__ import annotations

import cv2
import numpy as np

from topics.messages import CameraFrame, PixelEncoding

_TO_BGR = {
    PixelEncoding.YUYV: cv2.COLOR_YUV2BGR_YUYV,
    PixelEncoding.UYVY: cv2.COLOR_YUV2BGR_UYVY,
    PixelEncoding.MONO8: cv2.COLOR_GRAY2BGR,
}


def frame_to_bgr(frame: CameraFrame) -> np.ndarray:
    """The (h, w, 3) BGR image of a frame (no copy when it already is BGR)."""
    if frame.encoding is PixelEncoding.BGR8:
        return frame.data
    return cv2.cvtColor(frame.data, _TO_BGR[PixelEncoding(frame.encoding)])


PLANES = {"blue": 0, "green": 1, "red": 2}


def plane(bgr: np.ndarray, name: str) -> np.ndarray:
    """One colour plane ('blue', 'green', 'red') or 'gray' of a BGR image, uint8."""
    if name == "gray":
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
    return np.ascontiguousarray(bgr[:, :, PLANES[name]])
