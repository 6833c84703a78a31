"""Line fit difference, thesis Appendix A1, in closed form and vectorized.

    D(f1, f2) = 1/(y1 - y0) * integral_{y0}^{y1} (f1(y) - f2(y))**2 dy

With the difference polynomial written on t = (y - m)/h in [-1, 1] (m the midpoint, h the half
length) as A t**2 + B t + C, the mean of its square is

    (C + A/3)**2 + 4 A**2 / 45 + B**2 / 3,

a sum of non-negative terms: exactly symmetric, zero for identical fits, and free of the
cancellation the monomial form suffers far from y = 0.
"""

from __future__ import annotations

import numpy as np


def fit_difference(
    coeffs1: np.ndarray, coeffs2: np.ndarray, y0: np.ndarray | float, y1: np.ndarray | float
) -> np.ndarray:
    """Mean squared lateral difference (m^2) of fits `[..., 3]` over [y0, y1]; all broadcast.

    y1 == y0 gives the squared difference at that point (the limit of the mean).
    """
    d = np.asarray(coeffs1, dtype=float) - np.asarray(coeffs2, dtype=float)
    p, q, r = d[..., 0], d[..., 1], d[..., 2]
    y0 = np.asarray(y0, dtype=float)
    y1 = np.asarray(y1, dtype=float)
    m = 0.5 * (y0 + y1)
    h = 0.5 * (y1 - y0)
    big_a = p * h * h
    big_b = (2.0 * p * m + q) * h
    big_c = (p * m + q) * m + r
    return (big_c + big_a / 3.0) ** 2 + (4.0 / 45.0) * big_a**2 + big_b**2 / 3.0


def difference_matrix(
    coeffs_a: np.ndarray, coeffs_b: np.ndarray, y0: np.ndarray | float, y1: np.ndarray | float
) -> np.ndarray:
    """`(n, m)` matrix of A1 differences between `(n, 3)` and `(m, 3)` fits.

    y0 and y1 may be scalars or `(n, m)` arrays (e.g. the shorter valid length of each pair,
    as the Road Tracker uses in 8.2.3).
    """
    a = np.asarray(coeffs_a, dtype=float).reshape(-1, 3)
    b = np.asarray(coeffs_b, dtype=float).reshape(-1, 3)
    return fit_difference(a[:, None, :], b[None, :, :], y0, y1)
