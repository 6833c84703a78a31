"""Pixel conversions between the bus encodings, all through cv2.cvtColor.

Frames travel as YUV 4:2:2 (2 bytes a pixel, the cameras' native format, thesis 4.2) or BGR;
a consumer converts once with `to_bgr`. `from_bgr` packs BGR into 4:2:2 with OpenCV's own
BGR->YUV_YUYV/UYVY conversion, which is the inverse of the YUV->BGR one that `to_bgr` uses:
the same BT.601 limited-range coefficients, and each U/V is the average of the two pixels of a
pair. A BGR image whose pixel pairs are equal survives from_bgr -> to_bgr within 2 levels, and
re-encoding a decoded frame changes a byte by at most 1 (tests/camera/test_convert.py).
"""

from __future__ import annotations

import cv2
import numpy as np

from topics.messages import CHANNELS, PixelEncoding

E = PixelEncoding

_TO_BGR = {
    E.YUYV: cv2.COLOR_YUV2BGR_YUYV,
    E.UYVY: cv2.COLOR_YUV2BGR_UYVY,
    E.MONO8: cv2.COLOR_GRAY2BGR,
}
_FROM_BGR = {
    E.YUYV: cv2.COLOR_BGR2YUV_YUYV,
    E.UYVY: cv2.COLOR_BGR2YUV_UYVY,
    E.MONO8: cv2.COLOR_BGR2GRAY,
}


def to_bgr(data: np.ndarray, encoding: PixelEncoding | str) -> np.ndarray:
    """A (h, w, 3) BGR image from pixels in `encoding` (no copy when already BGR)."""
    enc = E(encoding)
    if enc is E.BGR8:
        return data
    return cv2.cvtColor(data, _TO_BGR[enc])


def from_bgr(img: np.ndarray, encoding: PixelEncoding | str, out: np.ndarray | None = None) -> np.ndarray:
    """Pixels in `encoding` from a BGR image; 4:2:2 needs an even width.

    `out`: an array to write them into when its shape and type fit (cvtColor's dst); otherwise
    a new one is returned."""
    enc = E(encoding)
    if enc is E.BGR8:
        return img
    if enc in (E.YUYV, E.UYVY) and img.shape[1] % 2:
        raise ValueError(f"YUV 4:2:2 needs an even width, got {img.shape[1]}")
    return cv2.cvtColor(img, _FROM_BGR[enc], dst=out)


def out_shape(height: int, width: int, encoding: PixelEncoding | str) -> tuple[int, ...]:
    """The array shape of a height x width image in `encoding`."""
    ch = CHANNELS[E(encoding)]
    return (height, width) if ch == 1 else (height, width, ch)


def convert(data: np.ndarray, src: PixelEncoding | str, dst: PixelEncoding | str,
            out: np.ndarray | None = None) -> np.ndarray:
    """Pixels from `src` to `dst` encoding, by the cheapest exact path.

    `out` is used (and returned) when the last step is a cvtColor from BGR and it fits."""
    s, d = E(src), E(dst)
    if s is d:
        return data
    if {s, d} == {E.YUYV, E.UYVY}:
        # Same samples, bytes swapped in pairs: Y0 U Y1 V <-> U Y0 V Y1.
        return np.ascontiguousarray(data[:, :, ::-1])
    if d is E.MONO8 and s in (E.YUYV, E.UYVY):
        return np.ascontiguousarray(data[:, :, 0 if s is E.YUYV else 1])
    return from_bgr(to_bgr(data, s), d, out)
