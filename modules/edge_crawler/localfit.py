"""Lean least-squares polynomial fits for the Edge Crawler's many short curves (A2).

Same result as lanegeom.polyfit_xy (centred, scaled normal equations) but solved from the
moments with a 3x3 Cramer's rule in plain floats: the crawler fits a few hundred curves per
frame, where numpy's per-call overhead, not arithmetic, is the cost.
"""

from __future__ import annotations

import numpy as np

from modules.edge_crawler.arrays import offsets


def _solve(m: list[list[float]], r: list[float]) -> list[float] | None:
    """Solve a small symmetric system (2x2 or 3x3) by Cramer's rule; None when singular."""
    if len(r) == 2:
        det = m[0][0] * m[1][1] - m[0][1] * m[1][0]
        if abs(det) < 1e-9:
            return None
        return [(r[0] * m[1][1] - m[0][1] * r[1]) / det, (m[0][0] * r[1] - r[0] * m[1][0]) / det]
    (a, b, c), (d, e, f), (g, h, i) = m
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if abs(det) < 1e-9:
        return None
    x = (r[0] * (e * i - f * h) - b * (r[1] * i - f * r[2]) + c * (r[1] * h - e * r[2])) / det
    y = (a * (r[1] * i - f * r[2]) - r[0] * (d * i - f * g) + c * (d * r[2] - r[1] * g)) / det
    z = (a * (e * r[2] - r[1] * h) - b * (d * r[2] - r[1] * g) + r[0] * (d * h - e * g)) / det
    return [x, y, z]


def poly_fit_t(t: np.ndarray, v: np.ndarray, order: int) -> tuple[list[float], float] | None:
    """Fit v = p0*t^2 + p1*t + p2 (order 2) or p1*t + p2 (order 1, p0 = 0) for t in about
    [-1, 1]; returns ([p0, p1, p2], sum of squared residuals) or None when degenerate."""
    powers = np.vander(t, 5)  # t^4 .. 1
    s4, s3, s2, s1, s0 = powers.sum(axis=0).tolist()
    r2, r1, r0 = (v @ powers[:, 2:]).tolist()  # sums of v t^2, v t, v
    vv = float(v @ v)
    if order == 2:
        sol = _solve([[s4, s3, s2], [s3, s2, s1], [s2, s1, s0]], [r2, r1, r0])
        if sol is None:
            return None
        sse = vv - (sol[0] * r2 + sol[1] * r1 + sol[2] * r0)
        return sol, max(sse, 0.0)
    sol = _solve([[s2, s1], [s1, s0]], [r1, r0])
    if sol is None:
        return None
    return [0.0, *sol], max(vv - (sol[0] * r1 + sol[1] * r0), 0.0)


def fit_x_of_y(x: np.ndarray, y: np.ndarray, order: int) -> tuple[np.ndarray, float] | None:
    """([a, b, c] of x = a*y^2 + b*y + c, mse in m^2), or None when y does not spread enough."""
    lo, hi = float(y.min()), float(y.max())
    mid, half = 0.5 * (hi + lo), 0.5 * (hi - lo)
    if half < 0.05:
        return None
    got = poly_fit_t((y - mid) / half, x, order)
    if got is None:
        return None
    (big_a, big_b, big_c), sse = got
    a = big_a / half**2
    b = big_b / half - 2.0 * big_a * mid / half**2
    c = big_c - big_b * mid / half + big_a * mid**2 / half**2
    return np.array([a, b, c]), sse / len(x)


def batch_fit_x_of_y(xy_list: list[np.ndarray], orders: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`fit_x_of_y` for many point sets at once: ([a, b, c] (n, 3), mse (n,), ok (n,)).

    Moments per set come from one `np.bincount` each, and the small systems are solved batched,
    so the cost no longer grows with numpy calls per curve.
    """
    n = len(xy_list)
    lens = np.array([len(a) for a in xy_list])
    ids = np.repeat(np.arange(n), lens)
    xy = np.concatenate(xy_list) if n else np.zeros((0, 2))
    x, y = xy[:, 0], xy[:, 1]
    first = offsets(lens)
    ymin, ymax = np.minimum.reduceat(y, first), np.maximum.reduceat(y, first)
    mid, half = 0.5 * (ymax + ymin), 0.5 * (ymax - ymin)
    ok = half >= 0.05
    # Per-set values spread to their points by `np.repeat` (sets are consecutive; cheaper than
    # indexing by `ids`), and every stack built once: numpy's per-call cost is what counts here.
    t = (y - np.repeat(mid, lens)) / np.repeat(np.where(ok, half, 1.0), lens)
    t2 = t * t
    t3 = t2 * t
    s = [lens.astype(float), *(np.bincount(ids, w, n) for w in (t, t2, t3, t3 * t))]  # sum of t^0: the count
    r = [np.bincount(ids, w, n) for w in (x, x * t, x * t2)]
    vv = np.bincount(ids, x * x, n)
    sol = np.zeros((n, 3))  # coefficients in t: t^2, t, 1
    two = orders == 2
    m3 = np.array([s[4], s[3], s[2], s[3], s[2], s[1], s[2], s[1], s[0]]).T.reshape(n, 3, 3)
    m2 = np.array([s[2], s[1], s[1], s[0]]).T.reshape(n, 2, 2)
    ok &= np.where(two, np.abs(np.linalg.det(m3)) > 1e-9, np.abs(np.linalg.det(m2)) > 1e-9)
    i3, i2 = np.flatnonzero(ok & two), np.flatnonzero(ok & ~two)
    if i3.size:
        sol[i3] = np.linalg.solve(m3[i3], np.array([r[2], r[1], r[0]]).T[i3][..., None])[..., 0]
    if i2.size:
        sol[i2, 1:] = np.linalg.solve(m2[i2], np.array([r[1], r[0]]).T[i2][..., None])[..., 0]
    sse = np.maximum(vv - (sol[:, 0] * r[2] + sol[:, 1] * r[1] + sol[:, 2] * r[0]), 0.0)
    h = np.where(ok, half, 1.0)
    a = sol[:, 0] / h**2
    b = sol[:, 1] / h - 2.0 * sol[:, 0] * mid / h**2
    c = sol[:, 2] - sol[:, 1] * mid / h + sol[:, 0] * mid**2 / h**2
    return np.column_stack([a, b, c]), sse / np.maximum(lens, 1), ok
