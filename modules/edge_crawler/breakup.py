"""Curve breakup, thesis 7.2.2, in image coordinates.

1) accept a curve whose 2nd-order fit mse is below a cutoff; 2) else accept it if no point lies
farther than a cutoff from the chord joining its endpoints; 3) else split it at the farthest
point and send both halves that are long enough back to 1; 4) keep what passed and is long enough.

`break_up` is the recursion for one curve; `break_up_many` runs it for all of a frame's curves
at once, one recursion level at a time on concatenated arrays (busy real frames have hundreds
of curves, where numpy's per-call cost was the Edge Crawler's largest share).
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


def _chord_and_far(p: np.ndarray, ids: np.ndarray, first: np.ndarray, last: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per segment of the concatenated points `p`: the largest chord distance and the local
    index of its first occurrence (as `np.argmax` on each segment)."""
    a, b = p[first], p[last]
    d = b - a
    n = np.hypot(d[:, 0], d[:, 1])
    short = n < 1.0
    ai, di, ni = a[ids], d[ids], np.where(short, 1.0, n)[ids]
    rel = p - ai
    dist = np.where(short[ids], np.hypot(rel[:, 0], rel[:, 1]),
                    np.abs(di[:, 0] * rel[:, 1] - di[:, 1] * rel[:, 0]) / ni)
    order = np.lexsort((-dist, ids))  # by segment, then farthest first; ties keep the first
    top = order[first]
    return dist[top], top - first


def _fit_mse_many(p: np.ndarray, ids: np.ndarray, first: np.ndarray, lens: np.ndarray) -> np.ndarray:
    """`fit_mse` of every segment at once (moments by `np.bincount`)."""
    m = len(first)
    lo_x, hi_x = np.minimum.reduceat(p[:, 0], first), np.maximum.reduceat(p[:, 0], first)
    lo_y, hi_y = np.minimum.reduceat(p[:, 1], first), np.maximum.reduceat(p[:, 1], first)
    along_y = (hi_y - lo_y) >= (hi_x - lo_x)
    t = np.where(along_y[ids], p[:, 1], p[:, 0])
    v = np.where(along_y[ids], p[:, 0], p[:, 1])
    half = 0.5 * np.maximum(hi_y - lo_y, hi_x - lo_x)
    flat = half < 1.0
    t = (t - (np.bincount(ids, t, m) / lens)[ids]) / np.where(flat, 1.0, half)[ids]
    tp = [np.ones_like(t), t, t * t, t * t * t, (t * t) ** 2]
    s = [np.bincount(ids, tp[k], m) for k in range(5)]
    r = [np.bincount(ids, v * tp[k], m) for k in range(3)]
    vv = np.bincount(ids, v * v, m)
    mat = np.stack([np.stack([s[4], s[3], s[2]], -1), np.stack([s[3], s[2], s[1]], -1),
                    np.stack([s[2], s[1], s[0]], -1)], 1)
    rhs = np.stack([r[2], r[1], r[0]], -1)
    ok = np.abs(np.linalg.det(mat)) >= 1e-9
    sol = np.zeros((m, 3))
    if ok.any():
        sol[ok] = np.linalg.solve(mat[ok], rhs[ok][..., None])[..., 0]
    mse = np.maximum(vv - (sol * rhs).sum(1), 0.0) / lens
    var = np.maximum(vv / lens - (r[0] / lens) ** 2, 0.0)
    mse = np.where(ok, mse, var)
    ptp_v = np.maximum.reduceat(v, first) - np.minimum.reduceat(v, first)
    return np.where(flat, np.where(ptp_v < 1, 0.0, np.inf), mse)


def break_up_many(runs: list[np.ndarray], mse_cutoff: float, chord_cutoff: float, min_length: int,
                  max_depth: int = 12) -> tuple[list[list[np.ndarray]], list[np.ndarray]]:
    """`break_up` of many curves at once, one level of the recursion at a time on concatenated
    arrays: (kept segments of each run, in `break_up`'s order; all discarded pieces)."""
    kept: list[tuple[int, int, np.ndarray]] = []
    dropped: list[np.ndarray] = []
    pending = [(i, 0, r) for i, r in enumerate(runs)]
    depth = 0
    while pending:
        long = [it for it in pending if len(it[2]) >= min_length]
        dropped += [it[2] for it in pending if len(it[2]) < min_length]
        if not long:
            break
        lens = np.array([len(it[2]) for it in long])
        first = np.r_[0, np.cumsum(lens)[:-1]]
        ids = np.repeat(np.arange(len(long)), lens)
        p = np.concatenate([it[2] for it in long]).astype(float)
        far, k = _chord_and_far(p, ids, first, first + lens - 1)
        accept = (far <= chord_cutoff) | (depth >= max_depth)
        rest = np.flatnonzero(~accept)
        if rest.size:
            sub = np.isin(ids, rest)
            sl = lens[rest]
            accept[rest] = _fit_mse_many(p[sub], np.repeat(np.arange(rest.size), sl),
                                         np.r_[0, np.cumsum(sl)[:-1]], sl) <= mse_cutoff
        pending = []
        for j, (i, off, pts) in enumerate(long):
            if accept[j]:
                kept.append((i, off, pts))
                continue
            kk = int(k[j])
            if kk == 0 or kk == len(pts) - 1:
                kk = len(pts) // 2
            pending += [(i, off, pts[: kk + 1]), (i, off + kk, pts[kk:])]
        depth += 1
    out: list[list[np.ndarray]] = [[] for _ in runs]
    for i, _off, pts in sorted(kept, key=lambda e: (e[0], e[1])):
        out[i].append(pts)
    return out, dropped
