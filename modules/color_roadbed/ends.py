"""Each window end moved to the road's own boundary near it (our addition to thesis 6.2).

The window of 6.2 is as wide as the road is expected to be. Where the visible pavement is
narrower (an overgrown road, grass creeping over its edge) the best window still spans the whole
road plus some grass, and its ends lie out on the grass by up to the width error: on hal.sim's
plumbrook 1-1.5 m, several working pixels. So each end gets its own search: within `radius` px
either side of it, the split of the row's profile into an inside and an outside part that
best fits two constant levels (least squares, inside lower than outside). The window still
decides where the road is; the profile decides where it stops.
"""

from __future__ import annotations

import numpy as np


def step_ends(profile: np.ndarray, ends: np.ndarray, outward: np.ndarray,
              radius: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Best two-level split near each end; (boundary, inside level, outside level), one per row.

    profile: (n, w) rows of a measure low inside the road and high outside. ends: (n,) window
    end columns (pixel edges, e.g. k - 0.5). outward: (n,) +1 when outside lies to the right, -1
    to the left. radius: (n,) px searched either side (at least 1). Pixels off the image take no
    part; a row where no split leaves a pixel on each side, or whose best split has the outside
    no higher than the inside, keeps its end and gets equal levels (no contrast).
    """
    n, w = profile.shape
    r_max = int(max(1, np.max(radius))) if n else 1
    # Pixels stepping outward, 0 = the first beyond the end: r + 1 inside and r + 1 outside, so
    # that the boundary may move r px either way with a pixel left on each side.
    steps = np.arange(-r_max - 1, r_max + 1)
    first_out = ends + 0.5 * outward  # centre of the first pixel beyond the end
    cols = np.round(first_out[:, None] + outward[:, None] * steps[None, :]).astype(int)
    in_image = (cols >= 0) & (cols < w)
    in_reach = (steps[None, :] >= -radius[:, None] - 1) & (steps[None, :] <= radius[:, None])
    wt = (in_image & in_reach).astype(float)
    vals = profile[np.arange(n)[:, None], np.clip(cols, 0, w - 1)] * wt
    # Split m puts span pixels [0, m) inside and [m, 2r) outside: prefix sums give both parts.
    c1 = np.concatenate([np.zeros((n, 1)), np.cumsum(wt, axis=1)], axis=1)
    cv = np.concatenate([np.zeros((n, 1)), np.cumsum(vals, axis=1)], axis=1)
    n_in, s_in = c1[:, 1:-1], cv[:, 1:-1]
    n_out, s_out = c1[:, -1:] - n_in, cv[:, -1:] - s_in
    with np.errstate(invalid="ignore", divide="ignore"):
        m_in, m_out = s_in / n_in, s_out / n_out
        # The residual sum of squares is the span's total minus this: maximise it.
        explained = s_in * m_in + s_out * m_out
    ok = (n_in >= 1) & (n_out >= 1) & (m_out > m_in)
    score = np.where(ok, explained, -np.inf)
    best = np.argmax(score, axis=1)
    rows = np.arange(n)
    found = np.isfinite(score[rows, best])
    split = best + 1  # index of the first outside pixel
    boundary = cols[rows, 0] - 0.5 * outward + outward * split
    lo = np.where(found, m_in[rows, best], 0.0)
    hi = np.where(found, m_out[rows, best], 0.0)
    return np.where(found, boundary, ends).astype(float), lo, hi


def road_beyond(profile: np.ndarray, ends: np.ndarray, outward: np.ndarray, level: np.ndarray,
                reach: np.ndarray, run: np.ndarray) -> np.ndarray:
    """Mask of ends beyond which, within `reach` px, the row looks like the window again for
    `run` px in a row (profile below `level`): the end bounds a band (a sidewalk, a strip of
    grass between road and sidewalk), not a region that ends there (thesis 6.2: the method
    is not valid where the road is bordered by pavement or sidewalk)."""
    n, w = profile.shape
    if n == 0:
        return np.zeros(0, dtype=bool)
    r_max = int(max(1, np.max(reach)))
    steps = np.arange(r_max)
    cols = np.round(ends[:, None] + outward[:, None] * (0.5 + steps[None, :])).astype(int)
    ok = (cols >= 0) & (cols < w) & (steps[None, :] < reach[:, None])
    like = ok & (profile[np.arange(n)[:, None], np.clip(cols, 0, w - 1)] < level[:, None])
    cs = np.concatenate([np.zeros((n, 1)), np.cumsum(like, axis=1)], axis=1)
    j = np.arange(1, r_max + 1)[None, :]
    back = j - run[:, None].astype(int)
    hits = (back >= 0) & (cs[np.arange(n)[:, None], j] - cs[np.arange(n)[:, None], np.clip(back, 0, r_max)]
                          >= run[:, None])
    return hits.any(axis=1)
