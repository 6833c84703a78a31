"""YUV 4:2:2 <-> BGR through cv2.cvtColor (thesis 4.2: the cameras deliver YUV 4:2:2)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from hal.camera import convert, from_bgr, to_bgr
from topics.messages import PixelEncoding as E


def yuyv_pattern(h: int = 48, w: int = 64) -> np.ndarray:
    """A YUYV test pattern: a luma ramp, chroma bars, and the extremes of every byte."""
    y = np.tile(np.linspace(0, 255, w).astype(np.uint8), (h, 1))
    u = np.repeat(np.linspace(0, 255, 8).astype(np.uint8), w // 16)  # per pixel pair
    v = np.repeat(np.linspace(255, 0, 8).astype(np.uint8), w // 16)
    out = np.empty((h, w, 2), np.uint8)
    out[:, :, 0] = y
    out[:, 0::2, 1] = u
    out[:, 1::2, 1] = v
    out[: h // 4, :, :] = 255  # saturate
    out[h // 4 : h // 2, :, 1] = 128  # grey ramp
    return out


def bt601_reference(yuyv: np.ndarray) -> np.ndarray:
    """Independent BT.601 limited-range YUV->BGR (luma below 16 clamped, as OpenCV does)."""
    y = yuyv[:, :, 0].astype(np.float64)
    u = np.repeat(yuyv[:, 0::2, 1], 2, axis=1).astype(np.float64) - 128
    v = np.repeat(yuyv[:, 1::2, 1], 2, axis=1).astype(np.float64) - 128
    c = 1.164 * np.maximum(y - 16, 0)
    bgr = np.stack([c + 2.018 * u, c - 0.391 * u - 0.813 * v, c + 1.596 * v], axis=-1)
    return np.clip(np.round(bgr), 0, 255).astype(np.uint8)


def test_yuyv_to_bgr_matches_cvtcolor_exactly() -> None:
    pat = yuyv_pattern()
    want = cv2.cvtColor(pat, cv2.COLOR_YUV2BGR_YUYV)
    assert np.array_equal(to_bgr(pat, E.YUYV), want)
    assert np.array_equal(to_bgr(pat, "yuyv"), want)
    assert np.abs(want.astype(int) - bt601_reference(pat)).max() <= 2


def test_uyvy_to_bgr_matches_cvtcolor_exactly() -> None:
    uyvy = np.ascontiguousarray(yuyv_pattern()[:, :, ::-1])
    want = cv2.cvtColor(uyvy, cv2.COLOR_YUV2BGR_UYVY)
    assert np.array_equal(to_bgr(uyvy, E.UYVY), want)
    # The same samples in the other byte order decode to the same picture.
    assert np.array_equal(want, to_bgr(yuyv_pattern(), E.YUYV))


def test_yuyv_uyvy_swap_is_exact_and_mono_is_luma() -> None:
    pat = yuyv_pattern()
    uyvy = convert(pat, E.YUYV, E.UYVY)
    assert uyvy[0, 0, 1] == pat[0, 0, 0] and uyvy[5, 3, 0] == pat[5, 3, 1]
    assert np.array_equal(convert(uyvy, E.UYVY, E.YUYV), pat)
    assert np.array_equal(convert(pat, E.YUYV, E.MONO8), pat[:, :, 0])
    assert np.array_equal(convert(uyvy, E.UYVY, E.MONO8), pat[:, :, 0])


def test_from_bgr_is_the_inverse_of_to_bgr() -> None:
    rng = np.random.default_rng(7)
    img = rng.integers(0, 256, (32, 40, 3), dtype=np.uint8)
    img[:, 1::2] = img[:, 0::2]  # 4:2:2 keeps one chroma per pair: make pairs equal
    for enc in (E.YUYV, E.UYVY):
        packed = from_bgr(img, enc)
        assert packed.shape == (32, 40, 2) and packed.dtype == np.uint8
        back = to_bgr(packed, enc)
        assert np.abs(back.astype(int) - img).max() <= 2
        # Re-encoding a decoded frame is stable to one level.
        assert np.abs(from_bgr(back, enc).astype(int) - packed).max() <= 1


def test_from_bgr_averages_the_chroma_of_a_pair() -> None:
    img = np.zeros((2, 2, 3), np.uint8)
    img[:, 0] = (255, 0, 0)  # blue
    img[:, 1] = (0, 0, 255)  # red
    packed = from_bgr(img, E.YUYV)
    u_blue = from_bgr(np.full((2, 2, 3), (255, 0, 0), np.uint8), E.YUYV)[0, 0, 1]
    u_red = from_bgr(np.full((2, 2, 3), (0, 0, 255), np.uint8), E.YUYV)[0, 0, 1]
    assert abs(int(packed[0, 0, 1]) - (int(u_blue) + int(u_red)) / 2) <= 1


def test_bgr_passes_through_and_odd_width_is_refused() -> None:
    img = np.zeros((4, 6, 3), np.uint8)
    assert to_bgr(img, E.BGR8) is img and from_bgr(img, E.BGR8) is img
    with pytest.raises(ValueError, match="even width"):
        from_bgr(np.zeros((4, 5, 3), np.uint8), E.YUYV)
