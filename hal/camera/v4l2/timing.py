"""Pure helpers of the V4L2 backend: raw buffer shapes and the exposure reading."""

from __future__ import annotations

import numpy as np

from topics.messages import CHANNELS, PixelEncoding


def raw_to_image(raw: np.ndarray, width: int, height: int, encoding: PixelEncoding) -> np.ndarray:
    """Shape OpenCV's raw buffer (often one row of bytes) as (h, w, ch) for `encoding`."""
    ch = CHANNELS[encoding]
    want = (height, width) if ch == 1 else (height, width, ch)
    if raw.shape == want:
        return raw
    if raw.size < width * height * ch:
        raise ValueError(f"buffer of {raw.size} bytes is short of {width}x{height}x{ch}")
    # Some drivers pad the buffer; the image is its first w*h*ch bytes.
    return np.ascontiguousarray(raw.reshape(-1)[: width * height * ch]).reshape(want)


V4L2_EXPOSURE_MANUAL = 1  # V4L2_CID_EXPOSURE_AUTO value; 0 auto, 2 shutter and 3 aperture priority


def manual_exposure_us(auto_mode: float, absolute: float) -> float | None:
    """Exposure in microseconds when the camera runs manual exposure, else None (unknown).

    OpenCV's V4L2 backend passes V4L2_CID_EXPOSURE_AUTO and V4L2_CID_EXPOSURE_ABSOLUTE through
    raw: the absolute value is in units of 100 us. Under auto exposure the value read back is
    not the exposure of a given frame, so it is not reported.
    """
    if int(auto_mode) != V4L2_EXPOSURE_MANUAL or absolute <= 0:
        return None
    return float(absolute) * 100.0
