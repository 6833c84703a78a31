"""A1 line fit difference: closed form, symmetric, exact against a fine numeric integral."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from modules.lanegeom.difference import difference_matrix, fit_difference

coef = st.tuples(st.floats(-0.02, 0.02), st.floats(-1.0, 1.0), st.floats(-10.0, 10.0))
interval = st.tuples(st.floats(-10.0, 20.0), st.floats(0.5, 60.0))


def _numeric(c1, c2, y0, y1, n=20000):
    """Composite Simpson rule on the difference polynomial (error ~1e-16 relative at n = 20000)."""
    y = np.linspace(y0, y1, n + 1)
    f = np.polyval(np.subtract(c1, c2), y) ** 2
    h = (y1 - y0) / n
    return h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum()) / (y1 - y0)


@settings(max_examples=200, deadline=None)
@given(coef, coef, interval)
def test_agrees_with_numeric_integral(c1, c2, iv):
    y0, length = iv
    got = float(fit_difference(np.array(c1), np.array(c2), y0, y0 + length))
    want = _numeric(c1, c2, y0, y0 + length)
    assert abs(got - want) <= 1e-9 * max(want, 1e-300) + 1e-300


@given(coef, coef, interval)
def test_symmetric_and_zero_for_identical(c1, c2, iv):
    y0, y1 = iv[0], iv[0] + iv[1]
    a, b = np.array(c1), np.array(c2)
    assert fit_difference(a, b, y0, y1) == fit_difference(b, a, y0, y1)
    assert fit_difference(a, a, y0, y1) == 0.0


def test_parallel_lines_differ_by_the_square_of_their_gap():
    assert fit_difference(np.array([0.0, 0.1, 1.0]), np.array([0.0, 0.1, -2.6]), 0, 40) == np.float64(3.6**2)


def test_matrix_matches_pairwise_calls_with_per_pair_lengths():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(5, 3)) * [0.01, 0.1, 2], rng.normal(size=(4, 3)) * [0.01, 0.1, 2]
    lengths = rng.uniform(5, 40, size=(5, 4))
    m = difference_matrix(a, b, 0.0, lengths)
    want = [[fit_difference(a[i], b[j], 0.0, lengths[i, j]) for j in range(4)] for i in range(5)]
    assert m.shape == (5, 4) and np.allclose(m, want, rtol=1e-14)
