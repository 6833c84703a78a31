"""Texture classification shared by the Texture and Side Camera Road Detectors (thesis 6.3, 6.4).

The measure is local variance, log-compressed: var = box(I^2) - box(I)^2 over a k x k window.
Why this one: it is two box filters (about 0.1 ms at 160x120, /work/shared/notes/opencv.md),
it is in the plain OpenCV wheel (LBP is not; ximgproc is out of our dependencies), and it
separates what matters here: smooth pavement from grass, brush and gravel, which are rough at
every orientation, so an orientation-selective Gabor bank (12-34 ms) buys little. Its known
weakness is the thesis's: large cracks and surface changes on the road read as rough.
"""

from __future__ import annotations

import cv2
import numpy as np


def local_variance(gray: np.ndarray, k: int) -> np.ndarray:
    """log(1 + local variance) of an 8-bit image over k x k windows, float32."""
    return local_moments(gray, k)[1]


def local_moments(gray: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(local mean, `local_variance`) over k x k windows, both float32."""
    f = gray.astype(np.float32)
    mean = cv2.boxFilter(f, -1, (k, k), borderType=cv2.BORDER_REFLECT)
    sq = cv2.boxFilter(f * f, -1, (k, k), borderType=cv2.BORDER_REFLECT)
    return mean, np.log1p(np.maximum(sq - mean * mean, 0.0))


def road_mask(texture: np.ndarray, seed: np.ndarray, k_sigma: float, margin: float, clean: int,
              band: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Pixels whose texture is no rougher than the seed region's (mean + k_sigma*std + margin),
    cleaned by a morphological open and close of `clean` px; also returns the threshold per row.

    With `band` > 0 the statistics are taken per row over the seed pixels within `band` rows, so
    the threshold follows the distance (far road reads rougher in the image: its blotches shrink
    into the variance window); rows beyond the seed reuse the nearest seeded row's threshold.
    """
    h = texture.shape[0]
    vals = texture[seed]
    if vals.size == 0:
        return np.zeros(texture.shape, bool), np.full(h, np.nan)
    thr = np.full(h, float(vals.mean() + k_sigma * vals.std() + margin))
    if band > 0:
        t = np.where(seed, texture, 0.0)
        n = seed.sum(axis=1).astype(float)
        s1, s2 = t.sum(axis=1), (t * t).sum(axis=1)
        ker = np.ones(2 * band + 1)
        n, s1, s2 = (np.convolve(a, ker, mode="same") for a in (n, s1, s2))
        ok = n >= 5
        if ok.any():
            mean = np.where(ok, s1 / np.maximum(n, 1), 0.0)
            std = np.sqrt(np.maximum(np.where(ok, s2 / np.maximum(n, 1), 0.0) - mean**2, 0.0))
            rows = np.flatnonzero(ok)
            nearest = rows[np.clip(np.searchsorted(rows, np.arange(h)), 0, len(rows) - 1)]
            thr = (mean + k_sigma * std + margin)[nearest]
    mask = (texture <= thr[:, None]).astype(np.uint8)
    if clean >= 2:
        ker = np.ones((clean, clean), np.uint8)
        mask = cv2.morphologyEx(cv2.morphologyEx(mask, cv2.MORPH_OPEN, ker), cv2.MORPH_CLOSE, ker)
    return mask.astype(bool), thr
