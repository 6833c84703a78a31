"""Sub-pixel placement of row boundaries (our addition to thesis 6.2-6.4).

A region detector's window end or region end is known only to its working pixel, and, for a
window of fixed width, only as well as the road width is known: a road a little narrower
than the window puts one end on the grass. Each end is moved to where the row's profile
crosses from the inside level to the outside one, within `radius` px of it: the number of
pixels of that span that are inside, counted fractionally by level (an area, not the first
crossing, so a grass tuft just inside the road does not pull the end in).
"""

from __future__ import annotations

import numpy as np


def refine_ends(profile: np.ndarray, ends: np.ndarray, outward: np.ndarray, inside: np.ndarray,
                outside: np.ndarray, radius: int) -> np.ndarray:
    """Sub-pixel boundary columns, one per row.

    profile: (n, w) rows of a measure low inside the region and high outside (e.g. |I - target|).
    ends: (n,) boundary columns (a pixel edge, e.g. k - 0.5). outward: (n,) +1 when outside lies
    to the right, -1 to the left. inside, outside: (n,) the two levels. A row without a crossing
    whose span leaves the image, or with no contrast, keeps its end.
    """
    n, w = profile.shape
    if n == 0 or radius <= 0:
        return ends.astype(float)
    # Pixel columns stepping outward from `radius` px inside the end to `radius` px beyond it.
    first_in = ends - 0.5 * outward  # centre of the last inside pixel
    steps = np.arange(-radius + 1, radius + 1)
    cols = np.round(first_in[:, None] + outward[:, None] * steps[None, :]).astype(int)
    valid = np.all((cols >= 0) & (cols < w), axis=1)
    vals = profile[np.arange(n)[:, None], np.clip(cols, 0, w - 1)]
    # Each pixel's share of inside (1 at the inside level, 0 at the outside level); their sum
    # is how many pixels of the span lie inside: the boundary, unbiased by a tuft on either side.
    span = outside - inside
    ok = valid & (span > 1e-6)
    share = np.clip((outside[:, None] - vals) / np.where(ok, span, 1.0)[:, None], 0.0, 1.0)
    pos = cols[:, 0] - 0.5 * outward + outward * share.sum(axis=1)
    return np.where(ok, pos, ends).astype(float)
