"""Column growth of the Side Camera Road Detector, with the boundary measured in each frame
(thesis 6.4; the measured levels, the step fit and the placement are our additions).

The Texture detector (6.3) calls road what is no rougher than its seed's mean + k std. On a 2 mm
side view road and shoulder differ by only about one log-variance unit, so a threshold set from
the road alone can lie past the shoulder's own level (everything is road) or inside the road's
own rough blotches (columns stop early). Here both levels are measured in the frame: the road
level is the seed's median, the outside level the median of the pixels above Otsu's split of
the frame's texture; a pixel's road share runs from 1 at the road level to 0 at the outside one.

Each column grows up from the bottom while its summed score (road +1 .. outside -1) climbs; it
stops once the sum has fallen `min_boundary` below its best (a boundary, not a hole: a rough
blotch inside the road costs less than the road beyond it earns back). The top is the best
point, optionally placed to a fraction of a pixel by the area of road near it
(`refine_tops`, as detect_common.refine does for rows). `step_tops` and `level_share` do the same
on another measure (the core's brightness placement).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Levels:
    road: float  # texture level of the road (seed median)
    outside: float  # texture level of what borders it
    spread: float  # robust std of the seed's texture

    @property
    def contrast(self) -> float:
        """Outside minus road level in units of the road's spread."""
        return (self.outside - self.road) / max(self.spread, 1e-6)


def measure_levels(texture: np.ndarray, seed: np.ndarray, bins: int = 64) -> Levels | None:
    """The road and outside texture levels of one frame (None without seed pixels).

    The outside level is the median of the pixels above Otsu's split of the frame's texture:
    the rougher of the two classes the view holds. A seed at or above the split (on the
    shoulder, or a view without road) gives the outside level = the road level (contrast 0)."""
    vals = texture[seed]
    if vals.size < 5:
        return None
    road = float(np.median(vals))
    spread = float(1.4826 * np.median(np.abs(vals - road)))
    split = _otsu(texture.ravel(), bins)
    above = texture[texture > split]
    if road >= split or above.size == 0:
        return Levels(road, road, spread)
    return Levels(road, float(np.median(above)), spread)


def _otsu(values: np.ndarray, bins: int) -> float:
    """Otsu's threshold of a 1-D sample (the split maximising the between-class variance)."""
    lo, hi = float(values.min()), float(values.max())
    if hi - lo < 1e-9:
        return hi
    step = (hi - lo) / bins
    hist = np.bincount(np.minimum(((values - lo) / step).astype(np.intp), bins - 1), minlength=bins)
    mids = lo + step * (np.arange(bins) + 0.5)
    w0 = np.cumsum(hist)
    w1 = w0[-1] - w0
    s0 = np.cumsum(hist * mids)
    m0 = s0 / np.maximum(w0, 1)
    m1 = (s0[-1] - s0) / np.maximum(w1, 1)
    between = w0 * w1 * (m0 - m1) ** 2
    return lo + step * (int(np.argmax(between[:-1])) + 1)


def road_share(texture: np.ndarray, levels: Levels, split: float = 0.5) -> np.ndarray:
    """Per pixel: 1 (road) to 0 (outside), 0.5 at `split` of the way from the road level to the
    outside level, linear over the span between the two levels."""
    span = max(levels.outside - levels.road, 1e-6)
    mid = levels.road + split * span
    return np.clip(0.5 + (mid - texture) / span, 0.0, 1.0)


def column_tops(share: np.ndarray, cols: np.ndarray, min_boundary: float, refine: int) -> np.ndarray:
    """Boundary row (a pixel edge, fractional) of each column grown from the bottom; NaN where
    the column does not start on road or meets no boundary before the top of the image."""
    h = share.shape[0]
    score = 2.0 * share[::-1, cols] - 1.0  # bottom row first; road +1, outside -1
    run = np.cumsum(score, axis=0)
    best = np.maximum.accumulate(run, axis=0)
    dropped = run < best - min_boundary
    has = dropped.any(axis=0)
    stop = np.where(has, np.argmax(dropped, axis=0), h)
    # The best point before the drop: how many rows from the bottom are road.
    masked = np.where(np.arange(h)[:, None] < stop[None, :], run, -np.inf)
    n_road = np.argmax(masked, axis=0) + 1
    ok = has & (run[n_road - 1, np.arange(len(cols))] > 0)
    top = h - n_road - 0.5  # the upper edge of the last road row
    if refine > 0:
        top = refine_tops(share[:, cols], top, refine)
    return np.where(ok, top, np.nan)


def refine_tops(share: np.ndarray, top: np.ndarray, radius: int) -> np.ndarray:
    """Each column's boundary within `radius` px of `top` (n,): the span's lower end minus how
    many of its pixels are road (their shares summed). A span leaving the image, or a NaN top,
    keeps its top."""
    h, n = share.shape
    finite = np.isfinite(top)
    lower = np.where(finite, top, 0.0) + radius  # lower edge of the span of 2 * radius rows
    rows = np.round(lower[:, None] - 0.5 - np.arange(2 * radius)[None, :]).astype(int)
    valid = finite & np.all((rows >= 0) & (rows < h), axis=1)
    vals = share[np.clip(rows, 0, h - 1), np.arange(n)[:, None]]
    return np.where(valid, lower - vals.sum(axis=1), top)


def step_tops(share: np.ndarray, top: np.ndarray, above: int, below: int) -> np.ndarray:
    """Each column's boundary from `below` px under `top` (n,) to `above` px over it, as the
    best single step: the row edge under which the span's summed score (road +1 .. outside -1)
    is highest. A span leaving the image, or a NaN top, keeps its top."""
    h, n = share.shape
    finite = np.isfinite(top)
    lower = np.where(finite, top, 0.0) + below
    rows = np.round(lower[:, None] - 0.5 - np.arange(above + below)[None, :]).astype(int)  # upwards
    valid = finite & np.all((rows >= 0) & (rows < h), axis=1)
    run = np.cumsum(2.0 * share[np.clip(rows, 0, h - 1), np.arange(n)[:, None]] - 1.0, axis=1)
    k = np.argmax(run, axis=1)
    n_road = np.where(run[np.arange(n), k] > 0, k + 1, 0)
    return np.where(valid, lower - n_road, top)


def level_share(values: np.ndarray, inside: float, outside: float) -> np.ndarray:
    """Per pixel: 1 at the inside level, 0 at the outside level, linear between (either sign)."""
    span = inside - outside
    return np.clip((values - outside) / span, 0.0, 1.0) if abs(span) > 1e-6 else np.ones(values.shape)
