"""Pure helpers of the V4L2 backend: frame numbers from buffer timestamps, raw buffer shapes."""

from __future__ import annotations

import numpy as np

from topics.messages import CHANNELS, PixelEncoding


class StampSequencer:
    """Numbers frames from their driver timestamps, counting missing periods as drops.

    A gap of 2.4 periods between two buffers means one frame between them was dropped; a gap
    under 1.5 periods means none. Without a known period every frame is simply the next one.
    """

    def __init__(self, period_ns: int) -> None:
        self.period_ns = period_ns
        self.last_ns: int | None = None
        self.sequence = -1

    def feed(self, stamp_ns: int) -> tuple[int, int]:
        """(sequence number, frames dropped just before this one)."""
        gap = 0
        if self.last_ns is not None and self.period_ns > 0:
            steps = round((stamp_ns - self.last_ns) / self.period_ns)
            gap = max(0, steps - 1)
        self.sequence += 1 + gap
        self.last_ns = stamp_ns
        return self.sequence, gap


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
