"""RANSAC line fit, thesis Appendix A4, vectorized over hypotheses.

All hypotheses are drawn at once, their small least-squares systems solved in one batched
`np.linalg.solve`, and all of them scored against all points in one `(hypotheses, points)`
array. Candidate fits from outside (the last lane result, as the Rake Edge Detector seeds it,
thesis 6.1) are scored alongside. The top k *distinct* fits are returned, best first, because
the Road Tracker uses the alternatives (A4, last paragraph).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from modules.lanegeom.difference import fit_difference


@dataclass(frozen=True, slots=True)
class RansacParams:
    """Knobs of A4. The match cutoff grows linearly from `cutoff_min` at `dist_min` to
    `cutoff_max` at `dist_max` (clamped outside), stricter near the vehicle."""

    order: int = 2
    n_hypotheses: int = 200
    sample_size: int = 0  # points per hypothesis; 0 = the minimum, order + 1
    cutoff_min: float = 0.15  # m
    cutoff_max: float = 0.5  # m
    dist_min: float = 5.0  # m ahead
    dist_max: float = 40.0  # m ahead
    top_k: int = 3
    distinct: float = 1.0  # m^2; returned fits differ from each other by more (A1 over dist_min..dist_max)
    refine: bool = True  # refit each returned fit to its inliers (least squares, A2)

    def __post_init__(self) -> None:
        if self.order not in (1, 2):
            raise ValueError(f"order must be 1 or 2, got {self.order}")
        if self.sample_size and self.sample_size < self.order + 1:
            raise ValueError(f"sample_size must be >= {self.order + 1} for order {self.order}, got {self.sample_size}")
        if self.n_hypotheses < 0 or self.top_k < 1:
            raise ValueError(f"need n_hypotheses >= 0 and top_k >= 1, got {self.n_hypotheses}, {self.top_k}")


@dataclass(frozen=True, slots=True)
class RansacCandidate:
    """One returned fit: `[a, b, c]`, its inlier count and inlier sum of squared X distances."""

    coeffs: np.ndarray
    inliers: int
    sse: float
    seed_index: int | None  # which seed it came from, None for a random hypothesis
    inlier_mask: np.ndarray

    @property
    def seeded(self) -> bool:
        return self.seed_index is not None


def match_cutoff(y: np.ndarray, p: RansacParams) -> np.ndarray:
    """Per-point X-distance cutoff (A4 step 2)."""
    return np.interp(y, [p.dist_min, p.dist_max], [p.cutoff_min, p.cutoff_max])


def ransac_fit(
    x: np.ndarray,
    y: np.ndarray,
    params: RansacParams | None = None,
    rng: np.random.Generator | None = None,
    seeds: np.ndarray | None = None,
) -> list[RansacCandidate]:
    """Top-k distinct RANSAC fits of x as a polynomial in y, best first (empty if too few points).

    `seeds` is an `(m, 3)` array of `[a, b, c]` candidate fits scored with the hypotheses; on a
    tie a seed wins. `rng` makes the result reproducible (default: a fresh unseeded Generator).
    Raises ValueError when x and y differ in length.
    """
    p = params or RansacParams()
    rng = rng if rng is not None else np.random.default_rng()
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:  # A4 pairs each x with its y; say so rather than fail to broadcast
        raise ValueError(f"x and y differ in length: {x.size} vs {y.size}")
    k = p.order + 1
    seeds_y = np.zeros((0, 3)) if seeds is None else np.asarray(seeds, dtype=float).reshape(-1, 3)
    if x.size == 0 or (x.size < k and not len(seeds_y)):
        return []
    # Work in t = (y - mid)/half in [-1, 1] so the batched normal equations stay well conditioned.
    mid = 0.5 * (y.max() + y.min())
    half = max(0.5 * (y.max() - y.min()), 1e-9)
    t = (y - mid) / half
    powers = np.vander(t, 3)  # (n, 3): t^2, t, 1
    hyp = _hypotheses(x, t, p, rng) if x.size >= k else np.zeros((0, 3))
    cand = np.vstack([_to_t(seeds_y, mid, half), hyp])
    n_seeds = len(seeds_y)
    cutoff = match_cutoff(y, p)
    count, sse, mask = _score(cand, powers, x, cutoff)
    order = np.lexsort((sse, -count))  # stable: seeds (first rows) win exact ties
    chosen = _distinct(cand, order, p, mid, half)
    out = []
    for i in chosen:
        coeffs, m = cand[i], mask[i]
        if p.refine and m.sum() >= k:
            refined = _lstsq_t(t[m], x[m], p.order)
            rc, rs, rm = _score(refined[None, :], powers, x, cutoff)
            if (rc[0], -rs[0]) >= (count[i], -sse[i]):
                coeffs, m = refined, rm[0]
        c, s = _score(coeffs[None, :], powers, x, cutoff)[:2]
        out.append(RansacCandidate(
            coeffs=_from_t(coeffs, mid, half), inliers=int(c[0]), sse=float(s[0]),
            seed_index=int(i) if i < n_seeds else None, inlier_mask=m,
        ))
    out.sort(key=lambda r: (-r.inliers, r.sse))
    return out


def _hypotheses(x: np.ndarray, t: np.ndarray, p: RansacParams, rng: np.random.Generator) -> np.ndarray:
    """`(h, 3)` t-space fits of random point subsets (A4 step 1); degenerate subsets dropped."""
    k = p.order + 1
    s = min(p.sample_size or k, x.size)
    if p.n_hypotheses == 0:
        return np.zeros((0, 3))
    idx = _distinct_indices(rng, x.size, p.n_hypotheses, s)
    ts, xs = t[idx], x[idx]
    full = np.zeros((p.n_hypotheses, 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        if s == k:  # the minimal sample: Newton's divided differences, elementwise
            f01 = (xs[:, 1] - xs[:, 0]) / (ts[:, 1] - ts[:, 0])
            if k == 2:
                full[:, 1], full[:, 2] = f01, xs[:, 0] - f01 * ts[:, 0]
            else:
                f12 = (xs[:, 2] - xs[:, 1]) / (ts[:, 2] - ts[:, 1])
                a = (f12 - f01) / (ts[:, 2] - ts[:, 0])
                full[:, 0] = a
                full[:, 1] = f01 - a * (ts[:, 0] + ts[:, 1])
                full[:, 2] = xs[:, 0] - f01 * ts[:, 0] + a * ts[:, 0] * ts[:, 1]
        else:  # least squares on a larger sample: batched normal equations
            design = np.stack([ts**j for j in range(p.order, -1, -1)], axis=-1)  # (h, s, k)
            normal = design.transpose(0, 2, 1) @ design
            rhs = (design.transpose(0, 2, 1) @ xs[..., None])[..., 0]
            ok = np.abs(np.linalg.det(normal)) > 1e-10
            normal[~ok] = np.eye(k)
            full[:, 3 - k:] = np.linalg.solve(normal, rhs[..., None])[..., 0]
            full[~ok] = np.nan
    return full[np.all(np.isfinite(full), axis=1)]


def _distinct_indices(rng: np.random.Generator, n: int, rows: int, s: int) -> np.ndarray:
    """`(rows, s)` indices into n points, distinct within each row, uniformly drawn.

    Draw the j-th index from n - j values, then step it over the ones already taken (in
    ascending order), the classic way to sample without replacement with no rejection loop.
    """
    taken = np.empty((rows, 0), dtype=np.int64)
    for j in range(s):
        new = rng.integers(0, n - j, rows)
        for col in np.sort(taken, axis=1).T:  # ascending: each step can expose the next one
            new += new >= col
        taken = np.column_stack([taken, new])
    return taken


def _score(cand: np.ndarray, powers: np.ndarray, x: np.ndarray, cutoff: np.ndarray):
    """Inlier counts, inlier sums of squared X distances and inlier masks (A4 steps 2-3)."""
    res = cand @ powers.T
    np.subtract(x, res, out=res)
    np.abs(res, out=res)
    mask = res < cutoff
    res *= mask
    return np.count_nonzero(mask, axis=1), np.einsum("ij,ij->i", res, res), mask


def _distinct(cand: np.ndarray, order: np.ndarray, p: RansacParams, mid: float, half: float) -> list[int]:
    """Up to top_k indices in rank order, each differing from those before by more than `distinct`."""
    ys = _from_t_many(cand[order], mid, half)
    alive = np.ones(len(order), dtype=bool)
    chosen: list[int] = []
    while alive.any() and len(chosen) < p.top_k:
        j = int(np.argmax(alive))  # the best one still alive
        chosen.append(int(order[j]))
        alive &= fit_difference(ys, ys[j], p.dist_min, p.dist_max) > p.distinct
    return chosen


def _lstsq_t(t: np.ndarray, x: np.ndarray, order: int) -> np.ndarray:
    sol, *_ = np.linalg.lstsq(np.vander(t, order + 1), x, rcond=None)
    full = np.zeros(3)
    full[3 - (order + 1):] = sol
    return full


def _to_t(coeffs: np.ndarray, mid: float, half: float) -> np.ndarray:
    """y-space `[a, b, c]` rows to t-space, with y = mid + half*t."""
    a, b, c = coeffs[:, 0], coeffs[:, 1], coeffs[:, 2]
    return np.column_stack([a * half**2, (2 * a * mid + b) * half, (a * mid + b) * mid + c])


def _from_t_many(coeffs: np.ndarray, mid: float, half: float) -> np.ndarray:
    a_t, b_t, c_t = coeffs[:, 0], coeffs[:, 1], coeffs[:, 2]
    a = a_t / half**2
    b = b_t / half - 2.0 * a_t * mid / half**2
    c = c_t - b_t * mid / half + a_t * mid**2 / half**2
    return np.column_stack([a, b, c])


def _from_t(coeffs: np.ndarray, mid: float, half: float) -> np.ndarray:
    return _from_t_many(coeffs[None, :], mid, half)[0]
