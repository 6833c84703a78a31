"""Sub-pixel placement of row boundaries (our addition to thesis 6.2-6.4).

A region detector's window end or region end is known only to its working pixel, and, for a
window of fixed width, only as well as the road width is known: a road a little narrower
than the window puts one end on the grass. Each end is moved to where the row's profile
crosses halfway between the inside and outside levels, searched within `radius` px of it.
"""

from __future__ import annotations

import numpy as np


def refine_ends(profile: np.ndarray, ends: np.ndarray, outward: np.ndarray, inside: np.ndarray,
                outside: np.ndarray, radius: int) -> np.ndarray:
    """Sub-pixel boundary columns, one per row.

    profile: (n, w) rows of a measure low inside the region and high outside (e.g. |I - target|).
    ends: (n,) boundary columns (a pixel edge, e.g. k - 0.5). outward: (n,) +1 when outside lies
    to the right, -1 to the left. inside, outside: (n,) the two levels. A row without a crossing
    within `radius` keeps its end.
    """
    n, w = profile.shape
    if n == 0 or radius <= 0:
        return ends.astype(float)
    level = 0.5 * (inside + outside)
    # Pixel columns stepping outward from `radius` px inside the end to `radius` px beyond it.
    first_in = ends - 0.5 * outward  # centre of the last inside pixel
    steps = np.arange(-radius + 1, radius + 1)
    cols = np.round(first_in[:, None] + outward[:, None] * steps[None, :]).astype(int)
    valid = (cols >= 0) & (cols < w)
    vals = profile[np.arange(n)[:, None], np.clip(cols, 0, w - 1)]
    above = valid & (vals >= level[:, None])
    # First pixel at or above the level, with an in-image pixel before it below the level.
    prev_below = np.zeros_like(above)
    prev_below[:, 1:] = valid[:, :-1] & (vals[:, :-1] < level[:, None])
    cross = above & prev_below
    has = cross.any(axis=1)
    j = np.argmax(cross, axis=1)
    jj = np.maximum(j, 1)
    r = np.arange(n)
    v0, v1 = vals[r, jj - 1], vals[r, jj]
    t = np.clip((level - v0) / np.maximum(v1 - v0, 1e-9), 0.0, 1.0)
    # Between the centres of the two pixels; the boundary is where the level is crossed.
    pos = cols[r, jj - 1] + outward * t
    return np.where(has & (j >= 1), pos, ends).astype(float)
