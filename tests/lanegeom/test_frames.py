"""Appendix C frames: WGS84 tangent plane world <-> local."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modules.lanegeom.frames import (
    LocalFrame,
    ecef_to_geodetic,
    geodetic_to_ecef,
    local_to_world,
    world_to_local,
)
from topics.messages.vehicle import PhysicalState


@settings(max_examples=60, deadline=None)
@given(st.floats(-80.0, 80.0), st.floats(-179.0, 179.0), st.floats(0.0, 360.0), st.floats(-100.0, 3000.0),
       st.integers(0, 2**32 - 1))
def test_round_trip_within_1mm_anywhere_within_2km(lat, lon, heading, alt, seed):
    rng = np.random.default_rng(seed)
    r = 2000.0 * np.sqrt(rng.random(500))
    th = rng.uniform(0, 2 * np.pi, 500)
    xy = np.column_stack([r * np.cos(th), r * np.sin(th)])
    st_ = PhysicalState(stamp=0, latitude=lat, longitude=lon, heading=heading, altitude=alt)
    la, lo = local_to_world(st_, xy)
    assert np.abs(world_to_local(st_, la, lo) - xy).max() < 1e-3


def test_ecef_round_trip_and_a_known_point():
    assert np.allclose(geodetic_to_ecef(0.0, 0.0, 0.0), [6378137.0, 0.0, 0.0])
    assert np.allclose(geodetic_to_ecef(90.0, 0.0, 0.0), [0.0, 0.0, 6356752.314245], atol=1e-6)
    lat, lon, alt = ecef_to_geodetic(geodetic_to_ecef(np.array([41.5, -33.0]), np.array([-81.6, 151.2]), np.array([200.0, -20.0])))
    assert np.allclose(lat, [41.5, -33.0], atol=1e-12) and np.allclose(alt, [200.0, -20.0], atol=1e-6)


def test_heading_and_axes_follow_appendix_c():
    # Facing east: a point 100 m ahead is east (longitude grows), one to the right is south.
    st_ = PhysicalState(stamp=0, latitude=41.5, longitude=-81.6, heading=90.0)
    lat, lon = local_to_world(st_, np.array([[0.0, 100.0], [100.0, 0.0]]))
    assert lon[0] > -81.6 and lat[0] == pytest.approx(41.5, abs=1e-6)
    assert lat[1] < 41.5 and lon[1] == pytest.approx(-81.6, abs=1e-6)
    # 0.001 deg of latitude at 41.5 N is about 111.06 m (meridian arc, independent formula).
    north = world_to_local(PhysicalState(stamp=0, latitude=41.5, longitude=-81.6, heading=0.0), [41.501], [-81.6])
    m = 6378137.0 * (1 - 0.00669438) / (1 - 0.00669438 * np.sin(np.radians(41.5005)) ** 2) ** 1.5
    assert north[0, 0] == pytest.approx(0.0, abs=1e-9) and north[0, 1] == pytest.approx(m * np.radians(0.001), abs=2e-3)
    f = LocalFrame(41.5, -81.6, 30.0)
    assert f.heading_to_local(np.array(45.0)) == pytest.approx(15.0)
    assert f.heading_to_world(np.array(-40.0)) == pytest.approx(-10.0)


def test_pose_change_between_two_states_moves_a_world_point_consistently():
    from modules.lanegeom.frames import pose_change
    from modules.lanegeom.pose import apply_to_points

    old = PhysicalState(stamp=0, latitude=41.5, longitude=-81.6, heading=350.0)
    lat, lon = local_to_world(old, np.array([[0.4, 12.0]]))
    new = PhysicalState(stamp=1, latitude=float(lat[0]), longitude=float(lon[0]), heading=5.0)
    ch = pose_change(old, new)
    assert (ch.dx, ch.dy) == pytest.approx((0.4, 12.0), abs=1e-6) and np.degrees(ch.dheading) == pytest.approx(15.0)
    # A world landmark seen from both states lands where the pose change puts it.
    la, lo = local_to_world(old, np.array([[3.0, 40.0]]))
    assert np.allclose(apply_to_points(ch, np.array([[3.0, 40.0]])), world_to_local(new, la, lo), atol=1e-3)
