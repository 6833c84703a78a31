"""Moving fits with a change of vehicle pose (8.2.2, 9.2)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modules.lanegeom.fit import Fit
from modules.lanegeom.pose import PoseChange, apply_to_fit, apply_to_points

Y = np.linspace(0.0, 40.0, 161)


@settings(max_examples=300, deadline=None)
@given(
    st.floats(-0.002, 0.002), st.floats(-0.3, 0.3), st.floats(-6.0, 6.0),
    st.floats(-0.5, 0.5), st.floats(-0.5, 2.0), st.floats(-2.0, 2.0),
)
def test_change_then_inverse_returns_the_fit_within_1mm_over_40m(a, b, c, dx, dy, dh_deg):
    """Realistic per-iteration changes: up to 2 m and 2 deg (20 deg/s at 10 Hz)."""
    f = Fit(a, b, c, valid_length=40.0)
    ch = PoseChange(dx, dy, np.radians(dh_deg))
    back = apply_to_fit(ch.inverse(), apply_to_fit(ch, f, reduce_length=False), reduce_length=False)
    assert np.abs(back.x_at(Y) - f.x_at(Y)).max() < 1e-3


def test_driving_forward_moves_the_line_back_and_shortens_it():
    f = Fit(0.001, 0.05, 1.8, valid_length=30.0)
    g = apply_to_fit(PoseChange(dy=5.0), f)
    assert np.allclose(g.x_at(Y - 5.0), f.x_at(Y), atol=1e-9)  # pure translation is exact
    assert g.valid_length == pytest.approx(25.0)
    assert apply_to_fit(PoseChange(dy=40.0), f).valid_length == 0.0


def test_turning_right_swings_points_ahead_to_the_left():
    p = apply_to_points(PoseChange(dheading=np.radians(90)), np.array([[0.0, 10.0]]))
    assert np.allclose(p, [[-10.0, 0.0]])


def test_then_and_inverse_compose():
    a, b = PoseChange(0.5, 3.0, 0.1), PoseChange(-0.2, 2.0, -0.05)
    pts = np.array([[1.0, 5.0], [-2.0, 20.0]])
    assert np.allclose(apply_to_points(a.then(b), pts), apply_to_points(b, apply_to_points(a, pts)))
    ident = a.then(a.inverse())
    assert np.allclose([ident.dx, ident.dy, ident.dheading], 0.0, atol=1e-12)
