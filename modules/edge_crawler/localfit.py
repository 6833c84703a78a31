"""A lean least-squares fit x = a*y^2 + b*y + c for the Edge Crawler's many short curves (A2).

Same result as lanegeom.polyfit_xy (centred, scaled normal equations) without its general
checks, because the crawler fits a few hundred curves per frame and the overhead dominates.
"""

from __future__ import annotations

import numpy as np


def fit_x_of_y(x: np.ndarray, y: np.ndarray, order: int) -> tuple[np.ndarray, float] | None:
    """([a, b, c], mse in m^2) or None when y does not spread enough for the order."""
    mid = 0.5 * (y.max() + y.min())
    half = 0.5 * (y.max() - y.min())
    if half < 0.05:
        return None
    t = (y - mid) / half
    cols = [t * t, t, np.ones_like(t)] if order == 2 else [t, np.ones_like(t)]
    design = np.stack(cols)
    gram = design @ design.T
    if abs(np.linalg.det(gram)) < 1e-9:
        return None
    sol = np.linalg.solve(gram, design @ x)
    res = x - sol @ design
    big_a, big_b, big_c = (sol if order == 2 else np.r_[0.0, sol])
    a = big_a / half**2
    b = big_b / half - 2.0 * big_a * mid / half**2
    c = big_c - big_b * mid / half + big_a * mid**2 / half**2
    return np.array([a, b, c]), float(res @ res) / len(x)
