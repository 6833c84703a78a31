"""Curve breakup, thesis 7.2.2, in image coordinates.

1) accept a curve whose 2nd-order fit mse is below a cutoff; 2) else accept it if no point lies
farther than a cutoff from the chord joining its endpoints; 3) else split it at the farthest
point and send both halves that are long enough back to 1; 4) keep what passed and is long enough.
"""

from __future__ import annotations

import numpy as np

from modules.edge_crawler.localfit import poly_fit_t


def fit_mse(pts: np.ndarray) -> float:
    """mse (px^2) of a 2nd-order fit along the curve's longer image axis."""
    p = pts.astype(float)
    span = p.max(axis=0) - p.min(axis=0)
    t, v = (p[:, 1], p[:, 0]) if span[1] >= span[0] else (p[:, 0], p[:, 1])
    half = 0.5 * float(span.max())
    if half < 1.0:
        return 0.0 if np.ptp(v) < 1 else float("inf")
    got = poly_fit_t((t - t.mean()) / half, v, 2)
    if got is None:
        return float(np.var(v))
    return got[1] / len(v)


def chord_distance(pts: np.ndarray) -> np.ndarray:
    """Each point's perpendicular distance (px) from the endpoint chord (from the start point
    when both ends coincide, as on a closed curve)."""
    p = pts.astype(float)
    a, b = p[0], p[-1]
    d = b - a
    n = float(np.hypot(*d))
    if n < 1.0:
        return np.hypot(*(p - a).T)
    return np.abs(d[0] * (p[:, 1] - a[1]) - d[1] * (p[:, 0] - a[0])) / n


def break_up(pts: np.ndarray, mse_cutoff: float, chord_cutoff: float, min_length: int,
             depth: int = 0, max_depth: int = 12) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(kept segments, discarded short pieces) of one curve."""
    if len(pts) < min_length:
        return [], [pts]
    # Steps 1 and 2 each accept on their own, so the cheaper chord test goes first.
    dist = chord_distance(pts)
    k = int(np.argmax(dist))
    if dist[k] <= chord_cutoff or depth >= max_depth or fit_mse(pts) <= mse_cutoff:
        return [pts], []
    if k == 0 or k == len(pts) - 1:
        k = len(pts) // 2
    kept, dropped = [], []
    for part in (pts[: k + 1], pts[k:]):
        a, b = break_up(part, mse_cutoff, chord_cutoff, min_length, depth + 1, max_depth)
        kept += a
        dropped += b
    return kept, dropped


def thin_centreline(pts: np.ndarray, max_width: float) -> np.ndarray | None:
    """The centre line of a thin closed curve (the outline of a paint dash or a narrow curb
    face), or None when the loop is wider than `max_width` px across its longer axis. A closed
    outline has two sides at every position along it; its centre is where the line is."""
    span = pts.max(axis=0) - pts.min(axis=0)
    ax = 1 if span[1] >= span[0] else 0
    t, v = pts[:, ax], pts[:, 1 - ax].astype(float)
    t0 = int(t.min())
    idx = t - t0
    n = int(idx.max()) + 1
    cnt = np.bincount(idx, minlength=n)
    lo = np.full(n, np.inf)
    hi = np.full(n, -np.inf)
    np.minimum.at(lo, idx, v)
    np.maximum.at(hi, idx, v)
    has = cnt > 0
    if not has.any() or float((hi[has] - lo[has]).max()) > max_width:
        return None
    mid = 0.5 * (lo[has] + hi[has])
    tt = np.flatnonzero(has) + t0
    out = np.column_stack([mid, tt]) if ax == 1 else np.column_stack([tt, mid])
    return np.round(out).astype(pts.dtype)
