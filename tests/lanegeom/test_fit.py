"""Fits: evaluation, sampling, weighted refits (A2) and the bus converters."""

import numpy as np
import pytest

from modules.lanegeom.fit import (
    Fit,
    fit_points,
    from_line_fit,
    polyfit_xy,
    refit,
    sample_points,
    to_line_fit,
)
from topics.messages.lines import LineKind, LinePosition


def test_polyfit_recovers_a_curve_far_ahead():
    true = np.array([0.0015, -0.08, 2.1])
    y = np.linspace(60.0, 120.0, 50)  # far from y = 0, where unscaled fits lose digits
    x = np.polyval(true, y)
    assert np.allclose(polyfit_xy(x, y, 2), true, rtol=1e-9, atol=1e-9)


def test_first_order_fit_has_no_curvature():
    y = np.linspace(0, 30, 31)
    a, b, c = polyfit_xy(0.1 * y - 1.0 + 0.001 * (y - 15) ** 2, y, 1)
    assert a == 0.0 and b == pytest.approx(0.1, abs=1e-9)


def test_weights_pull_the_fit_towards_heavy_points():
    y = np.arange(10.0)
    x = np.where(y < 5, 0.0, 1.0)
    w = np.where(y < 5, 100.0, 1.0)
    heavy_low = polyfit_xy(x, y, 1, weights=w)
    assert abs(np.polyval(heavy_low, 2.0)) < 0.05
    assert abs(np.polyval(polyfit_xy(x, y, 1), 2.0)) > 0.1


def test_too_few_distinct_points_is_an_error():
    with pytest.raises(ValueError, match="3 distinct"):
        polyfit_xy([1.0, 2.0, 3.0], [5.0, 5.0, 6.0], 2)


def test_sample_reaches_the_length_and_lies_on_the_fit():
    f = Fit(0.001, 0.02, -1.8, valid_length=25.0)
    pts = f.sample(step=1.0)
    assert pts[0, 1] == 0.0 and pts[-1, 1] == 25.0 and len(pts) == 26
    assert np.allclose(pts[:, 0], f.x_at(pts[:, 1]))


def test_shift_moves_only_c_and_refit_keeps_fields():
    f = Fit(0.001, 0.02, -1.8, valid_length=25.0, strength=3.0, sources=frozenset({"rake"}))
    g = f.shifted(3.6)
    assert (g.a, g.b, g.c) == (f.a, f.b, pytest.approx(1.8))
    h = refit(g, sample_points(np.array([0.0, 0.1, 0.0]), 20.0), order=1)
    assert h.b == pytest.approx(0.1) and h.sources == f.sources and h.strength == 3.0
    assert fit_points(h.sample(), order=1, valid_length=5.0).valid_length == 5.0


def test_line_fit_round_trip_with_tracker_strength_scale():
    f = Fit(0.001, 0.02, -1.8, valid_length=25.0, strength=7.0, sources=frozenset({"rake", "edge"}),
            position=LinePosition.LEFT, start=4.0, kind=LineKind.PAINT)
    msg = to_line_fit(f, strength_scale=10.0)
    assert msg.confidence == pytest.approx(0.7) and msg.source == "edge+rake"
    assert from_line_fit(msg, strength_scale=10.0) == f
    assert to_line_fit(Fit(0, 0, 0, strength=30.0), strength_scale=10.0).confidence == 1.0
