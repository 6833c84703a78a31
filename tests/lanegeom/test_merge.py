"""A3 line fit merging."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modules.lanegeom.fit import Fit, sample_points
from modules.lanegeom.merge import MergeParams, merge_fits

coef = st.tuples(st.floats(-0.003, 0.003), st.floats(-0.1, 0.1), st.floats(-0.5, 0.5))
length = st.floats(5.0, 40.0)


def _fit(c, length_, **kw):
    return Fit(*c, valid_length=length_, **kw)


@settings(max_examples=100, deadline=None)
@given(coef, coef, length, length)
def test_alpha_one_gives_line_one_up_to_the_shorter_length(c1, c2, l1, l2):
    one, two = _fit(c1, l1), _fit(c2, l2)
    res = merge_fits(one, two, alpha=1.0, force=True)
    b = min(l1, l2)
    want = sample_points(one.coeffs, b, 0.5)
    assert np.allclose(res.points[: len(want)], want, atol=1e-12)
    if l1 >= l2:  # line 1 is also the longer line: the merged fit is line 1 itself
        y = np.linspace(0, l1, 50)
        assert np.abs(res.fit.x_at(y) - one.x_at(y)).max() < 1e-9


@settings(max_examples=100, deadline=None)
@given(coef, length, st.floats(0.3, 2.0))
def test_aborts_above_the_variance_threshold_unless_forced(c1, l1, slope):
    # Line 2 crosses line 1: the closest-point distances spread far more than the threshold.
    one = _fit(c1, l1)
    two = Fit(c1[0], c1[1] + slope, c1[2], valid_length=l1)
    p = MergeParams(max_variance=0.05, max_mean_fraction=100.0)
    res = merge_fits(one, two, alpha=0.5, params=p)
    assert res.variance > p.max_variance and res.aborted and res.fit is None
    forced = merge_fits(one, two, alpha=0.5, params=p, force=True)
    assert not forced.aborted and forced.variance == res.variance


def test_aborts_when_the_mean_gap_is_over_a_fraction_of_the_lane_width():
    one = Fit(0.0, 0.0, 0.0, valid_length=30.0)
    p = MergeParams(max_mean_fraction=0.25, lane_width=3.6)
    assert merge_fits(one, one.shifted(1.0), params=p).fit is None  # 1.0 > 0.9
    assert merge_fits(one, one.shifted(0.8), params=p).fit is not None


def test_strength_length_sources_and_the_shifted_tail():
    short = Fit(0.0, 0.0, 0.2, valid_length=10.0, strength=4.0, sources=frozenset({"rake", "edge"}))
    long_ = Fit(0.002, 0.0, -0.2, valid_length=30.0, strength=6.0, sources=frozenset({"edge", "lidar"}))
    res = merge_fits(short, long_, alpha=0.5, params=MergeParams(strength_fraction=0.25))
    m = res.fit
    assert m.strength == pytest.approx(6.0 + 0.25 * 4.0)
    assert m.valid_length == pytest.approx(0.5 * 10 + 0.5 * 30)
    assert m.sources == {"rake", "edge", "lidar"}
    tail = res.points[res.points[:, 1] > 10.0]
    # The tail has the longer line's shape, shifted to start where the merged head ends.
    head_end = res.points[res.points[:, 1] <= 10.0][-1]
    want = long_.x_at(tail[:, 1]) - (long_.x_at(10.0) - head_end[0])
    assert np.allclose(tail[:, 0], want)
    assert head_end[0] == pytest.approx(0.5 * 0.2 + 0.5 * (-0.2 + 0.002 * 100), abs=0.05)


def test_alpha_out_of_range_is_an_error():
    f = Fit(0, 0, 0, valid_length=10)
    with pytest.raises(ValueError, match="alpha"):
        merge_fits(f, f, alpha=1.5)
