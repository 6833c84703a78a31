"""Benchmark of the vectorized lane geometry against plain per-item loops, in the same run.

- RANSAC (thesis A4): 400 points, 200 hypotheses of a 2nd-order fit, vs a loop that fits each
  hypothesis with np.polyfit and scores it with np.polyval.
- A1 line fit difference over a 40x30 matrix of fits, vs a loop over pairs with numpy's
  polynomial helpers (polysub, polymul, polyint).

Prints one JSON object: median milliseconds of each, and the speedup ratio (goal >= 10x).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable

import numpy as np

from modules.lanegeom.difference import difference_matrix
from modules.lanegeom.ransac import RansacParams, match_cutoff, ransac_fit

GOAL = 10.0


def _median_ms(fn: Callable[[], object], repeats: int) -> float:
    fn()  # warm up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def _ransac_loop(x: np.ndarray, y: np.ndarray, p: RansacParams, rng: np.random.Generator) -> np.ndarray:
    """The plain version: one hypothesis at a time."""
    cutoff = match_cutoff(y, p)
    best, best_key = None, (-1, 0.0)
    for _ in range(p.n_hypotheses):
        idx = rng.choice(x.size, p.order + 1, replace=False)
        coeffs = np.polyfit(y[idx], x[idx], p.order)
        res = np.abs(x - np.polyval(coeffs, y))
        inl = res < cutoff
        key = (int(inl.sum()), -float((res[inl] ** 2).sum()))
        if key > best_key:
            best, best_key = coeffs, key
    return best


def _a1_loop(a: np.ndarray, b: np.ndarray, y0: float, y1: float) -> np.ndarray:
    out = np.empty((len(a), len(b)))
    for i in range(len(a)):
        for j in range(len(b)):
            d = np.polysub(a[i], b[j])
            prim = np.polyint(np.polymul(d, d))
            out[i, j] = (np.polyval(prim, y1) - np.polyval(prim, y0)) / (y1 - y0)
    return out


def main() -> None:
    rng = np.random.default_rng(0)
    n = 400
    y = rng.uniform(3.0, 40.0, n)
    x = np.polyval([0.002, -0.05, 1.7], y) + rng.normal(0, 0.05, n)
    bad = rng.random(n) < 0.4
    x[bad] = rng.uniform(-6, 6, bad.sum())
    p = RansacParams(n_hypotheses=200, cutoff_min=0.1, cutoff_max=0.2, top_k=3)
    ransac_vec = _median_ms(lambda: ransac_fit(x, y, p, np.random.default_rng(1)), 30)
    ransac_loop = _median_ms(lambda: _ransac_loop(x, y, p, np.random.default_rng(1)), 5)

    fa = rng.normal(size=(40, 3)) * [0.002, 0.1, 2.0]
    fb = rng.normal(size=(30, 3)) * [0.002, 0.1, 2.0]
    assert np.allclose(difference_matrix(fa, fb, 0.0, 40.0), _a1_loop(fa, fb, 0.0, 40.0), rtol=1e-9, atol=1e-9)
    a1_vec = _median_ms(lambda: difference_matrix(fa, fb, 0.0, 40.0), 200)
    a1_loop = _median_ms(lambda: _a1_loop(fa, fb, 0.0, 40.0), 5)

    result = {
        "ransac_400pts_200hyp": {"vectorized_ms": round(ransac_vec, 3), "loop_ms": round(ransac_loop, 3),
                                 "speedup": round(ransac_loop / ransac_vec, 1), "goal": GOAL},
        "a1_matrix_40x30": {"vectorized_ms": round(a1_vec, 4), "loop_ms": round(a1_loop, 3),
                            "speedup": round(a1_loop / a1_vec, 1), "goal": GOAL},
    }
    result["meets_goal"] = all(v["speedup"] >= GOAL for v in result.values())
    print(json.dumps(result))


if __name__ == "__main__":
    main()
