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

from modules.edge_crawler.arrays import append, offsets, prepend, split_rows, take_rows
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
    t, v = pts[:, ax], pts[:, 1 - ax]
    # Both sides' positions at each t: sorted by (t, v), a run of equal t starts at its
    # smallest v and ends at its largest (one sort instead of slow ufunc.at scatters).
    order = np.lexsort((v, t))
    ts, vs = t[order], v[order].astype(float)
    first = np.flatnonzero(prepend(True, ts[1:] != ts[:-1]))
    last = append(first[1:] - 1, len(ts) - 1)
    lo, hi = vs[first], vs[last]
    if not len(first) or float((hi - lo).max()) > max_width:
        return None
    mid = 0.5 * (lo + hi)
    tt = ts[first]
    out = np.column_stack([mid, tt]) if ax == 1 else np.column_stack([tt, mid])
    return np.round(out).astype(pts.dtype)


def thin_centrelines(loops: list[np.ndarray], max_width: float) -> list[np.ndarray | None]:
    """`thin_centreline` of every loop at once (a frame has a few dozen closed curves, where a
    call each cost more than the work): one sort of a single (loop, t, v) key for all of them."""
    if not loops:
        return []
    lens = np.array([len(p) for p in loops])
    pts = np.concatenate(loops)
    _span, along_y, t, v = _longer_axis(pts, offsets(lens), lens)
    t, v = t.astype(np.int64), v.astype(np.int64)
    t0, v0 = int(t.min()), int(v.min())
    nt, nv = int(t.max()) - t0 + 1, int(v.max()) - v0 + 1
    # Sorting one integer key is several times faster than `np.lexsort` of the three.
    line = np.repeat(np.arange(len(loops), dtype=np.int64), lens) * nt + (t - t0)
    key = np.sort(line * nv + (v - v0))
    line, vs = key // nv, (key % nv + v0).astype(float)
    # A run of equal (loop, t) starts at its smallest v and ends at its largest.
    starts = np.flatnonzero(prepend(True, line[1:] != line[:-1]))
    ends = append(starts[1:] - 1, len(key) - 1)
    lo, hi = vs[starts], vs[ends]
    owner, tt = line[starts] // nt, line[starts] % nt + t0
    loop_runs = offsets(np.bincount(owner, minlength=len(loops)))
    wide = (np.maximum.reduceat(hi - lo, loop_runs) > max_width).tolist()
    mid = 0.5 * (lo + hi)
    col_y = along_y[owner][:, None]
    out = np.round(np.where(col_y, np.column_stack([mid, tt]), np.column_stack([tt, mid]))).astype(pts.dtype)
    # Each centre line in its own loop's dtype (the concatenation takes the widest).
    return [None if w else c if c.dtype == lp.dtype else c.astype(lp.dtype)
            for w, c, lp in zip(wide, split_rows(out, loop_runs[1:]), loops, strict=True)]


def _longer_axis(p: np.ndarray, first: np.ndarray, lens: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per segment of the concatenated points `p` (`lens` points from `first`): its (x, y) span,
    whether it is taller than wide, and per point t (the coordinate along the segment's longer
    axis) and v (along the other)."""
    span = np.maximum.reduceat(p, first) - np.minimum.reduceat(p, first)
    along_y = span[:, 1] >= span[:, 0]
    pick = np.repeat(along_y, lens)
    return span, along_y, np.where(pick, p[:, 1], p[:, 0]), np.where(pick, p[:, 0], p[:, 1])


def _chord_and_far(p: np.ndarray, first: np.ndarray, lens: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per segment of the concatenated points `p` (segments of `lens` points from `first`): the
    largest chord distance and the local index of its first occurrence (as `np.argmax` on each)."""
    last = first + lens - 1
    a, b = take_rows(p, first), take_rows(p, last)
    d = b - a
    n = np.hypot(d[:, 0], d[:, 1])
    short = n < 1.0
    # Per point values of its segment by `np.repeat` (segments are consecutive).
    ai, di, ni = np.repeat(a, lens, axis=0), np.repeat(d, lens, axis=0), np.repeat(np.where(short, 1.0, n), lens)
    rel = p - ai
    dist = np.where(np.repeat(short, lens), np.hypot(rel[:, 0], rel[:, 1]),
                    np.abs(di[:, 0] * rel[:, 1] - di[:, 1] * rel[:, 0]) / ni)
    far = np.maximum.reduceat(dist, first)
    pos = np.arange(len(dist))
    top = np.minimum.reduceat(np.where(dist == np.repeat(far, lens), pos, len(dist)), first)
    return far, top - first


def _gather(points: np.ndarray, a: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segments [a, a + n) of `points` concatenated: (points, segment id per point, offsets)."""
    first = offsets(n)
    ids = np.repeat(np.arange(len(a)), n)
    return take_rows(points, np.repeat(a - first, n) + np.arange(len(ids))), ids, first


def _fit_mse_many(p: np.ndarray, ids: np.ndarray, first: np.ndarray, lens: np.ndarray) -> np.ndarray:
    """`fit_mse` of every segment at once (moments by `np.bincount`)."""
    m = len(first)
    span, along_y, t, v = _longer_axis(p, first, lens)
    half = 0.5 * np.maximum(span[:, 1], span[:, 0])
    flat = half < 1.0
    t = (t - np.repeat(np.bincount(ids, t, m) / lens, lens)) / np.repeat(np.where(flat, 1.0, half), lens)
    t2 = t * t
    # The sum of t^0 is the segment length.
    s = [lens.astype(float), *(np.bincount(ids, w, m) for w in (t, t2, t2 * t, t2 * t2))]
    r = [np.bincount(ids, w, m) for w in (v, v * t, v * t2)]
    vv = np.bincount(ids, v * v, m)
    mat = np.array([s[4], s[3], s[2], s[3], s[2], s[1], s[2], s[1], s[0]]).T.reshape(m, 3, 3)
    rhs = np.stack([r[2], r[1], r[0]], -1)  # C order: the row sums below add in its order
    ok = np.abs(np.linalg.det(mat)) >= 1e-9
    sol = np.zeros((m, 3))
    if ok.any():
        sol[ok] = np.linalg.solve(mat[ok], rhs[ok][..., None])[..., 0]
    mse = np.maximum(vv - (sol * rhs).sum(1), 0.0) / lens
    var = np.maximum(vv / lens - (r[0] / lens) ** 2, 0.0)
    mse = np.where(ok, mse, var)
    ptp_v = np.where(along_y, span[:, 0], span[:, 1])  # v's span is the shorter axis'
    return np.where(flat, np.where(ptp_v < 1, 0.0, np.inf), mse)


def break_up_many(runs: list[np.ndarray], mse_cutoff: float, chord_cutoff: float, min_length: int,
                  max_depth: int = 12) -> tuple[list[list[np.ndarray]], list[np.ndarray]]:
    """`break_up` of many curves at once, one level of the recursion at a time: every segment
    is a [start, end] index pair into all runs concatenated, so a level is a few array
    operations whatever the number of segments. Returns the kept segments of each run (in
    `break_up`'s order: along the run) and all discarded pieces."""
    if not runs:
        return [], []
    offs = np.cumsum([0, *[len(r) for r in runs]])
    points = np.concatenate(runs).astype(float)
    a, b = offs[:-1].copy(), offs[1:] - 1  # inclusive ends
    kept: list[tuple[np.ndarray, np.ndarray]] = []
    dropped: list[tuple[np.ndarray, np.ndarray]] = []
    depth = 0
    while a.size:
        n = b - a + 1
        short = n < min_length
        dropped.append((a[short], b[short]))
        a, b, n = a[~short], b[~short], n[~short]
        if not a.size:
            break
        p, ids, first = _gather(points, a, n)
        far, k = _chord_and_far(p, first, n)
        accept = (far <= chord_cutoff) | (depth >= max_depth)
        if not accept.all():
            # Every segment's mse, not just the undecided ones': each segment's value is its
            # own, and one gather of the points less is cheaper than the extra arithmetic.
            accept |= _fit_mse_many(p, ids, first, n) <= mse_cutoff
        kept.append((a[accept], b[accept]))
        split = ~accept
        k, nn, ar, br = k[split], n[split], a[split], b[split]
        k = np.where((k == 0) | (k == nn - 1), nn // 2, k)
        a, b = np.concatenate([ar, ar + k]), np.concatenate([ar + k, br])
        depth += 1

    def pieces(pairs: list[tuple[np.ndarray, np.ndarray]]) -> list[tuple[int, np.ndarray]]:
        sa = np.concatenate([x for x, _ in pairs]) if pairs else np.zeros(0, int)
        sb = np.concatenate([y for _, y in pairs]) if pairs else np.zeros(0, int)
        order = np.argsort(sa, kind="stable")
        sa, sb = sa[order], sb[order]
        run = np.searchsorted(offs, sa, side="right") - 1
        lo, hi = sa - offs[run], sb - offs[run] + 1
        return [(r, runs[r][x:y]) for r, x, y in zip(run.tolist(), lo.tolist(), hi.tolist(), strict=True)]

    out: list[list[np.ndarray]] = [[] for _ in runs]
    for r, seg in pieces(kept):
        out[r].append(seg)
    return out, [seg for _, seg in pieces(dropped)]
