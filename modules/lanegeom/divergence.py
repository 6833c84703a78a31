"""Path divergence detection, thesis Appendix A5.

Both paths are `(n, 2)` local-frame points about equally spaced (the Lane Observer's 1 m
points, 9.3). Headings follow Appendix C: radians clockwise from +y.
"""

from __future__ import annotations

import numpy as np


def path_headings(points: np.ndarray) -> np.ndarray:
    """Heading of each step between successive points, `(n-1,)` radians clockwise from +y."""
    d = np.diff(np.asarray(points, dtype=float), axis=0)
    return np.arctan2(d[:, 0], d[:, 1])


def divergence_index(
    map_path: np.ndarray, sensor_path: np.ndarray, threshold: float, window: int = 5
) -> int | None:
    """First point index where the paths' headings differ by more than `threshold` rad.

    Steps of A5: headings of successive points of both paths, their absolute (wrapped)
    difference, a flat smoothing filter of `window` points, the first value over the
    threshold. Returns None when the paths never diverge. Paths of different lengths are
    compared over the shorter one.
    """
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    n = min(len(map_path), len(sensor_path))
    if n < 2:
        return None
    diff = path_headings(map_path[:n]) - path_headings(sensor_path[:n])
    diff = np.abs((diff + np.pi) % (2.0 * np.pi) - np.pi)  # wrap so 359 deg vs 1 deg is 2 deg
    # Flat filter, normalised by the samples it actually covers so the ends are not damped.
    kernel = np.ones(window)
    smooth = np.convolve(diff, kernel, mode="same") / np.convolve(np.ones_like(diff), kernel, mode="same")
    over = np.flatnonzero(smooth > threshold)
    return int(over[0]) if over.size else None
