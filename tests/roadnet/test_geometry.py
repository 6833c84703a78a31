"""Local tangent plane, centreline smoothness and the road graph on the real RNDFs."""

from __future__ import annotations

import numpy as np
import pytest

from modules.roadnet import LaneId, LocalTangentPlane, RoadGraph, load_rndf
from modules.roadnet.centerline import Polyline, catmull_rom
from tests.conftest import DATA

RNDF = DATA / "rndf"


@pytest.fixture(scope="module")
def sample() -> RoadGraph:
    return RoadGraph(load_rndf(RNDF / "darpa_sample_rndf_rev1.5.rndf"))


def test_ltp_distances_and_round_trip() -> None:
    ltp = LocalTangentPlane(38.87, -77.20)
    # One arc-minute of latitude is about 1852 m (1849.5 at 38.87 deg on WGS84).
    en = ltp.to_en(38.87 + 1 / 60, -77.20)
    assert abs(en[0]) < 1e-6 and en[1] == pytest.approx(1849.5, abs=1.0)
    lat = 38.87 + np.linspace(-0.01, 0.01, 7)
    lon = -77.20 + np.linspace(0.012, -0.012, 7)
    e = ltp.to_en(lat, lon)
    back_lat, back_lon = ltp.to_latlon(e[:, 0], e[:, 1])
    assert np.abs(back_lat - lat).max() * 111e3 < 1e-3  # < 1 mm
    assert np.abs(back_lon - lon).max() * 87e3 < 1e-3


def test_centreline_passes_through_every_waypoint(sample: RoadGraph) -> None:
    for g in sample.lanes.values():
        at = g.curve.at(g.waypoint_s)
        assert np.abs(at - g.waypoints_en).max() < 1e-6, g.id
        assert np.all(np.diff(g.waypoint_s) > 0), g.id


def _turning(points: np.ndarray) -> np.ndarray:
    d = np.diff(points, axis=0)
    ang = np.arctan2(d[:, 1], d[:, 0])
    return np.abs((np.diff(ang) + np.pi) % (2 * np.pi) - np.pi)


def test_centreline_is_smooth_where_the_polyline_is_not(sample: RoadGraph) -> None:
    lane = sample.lanes[LaneId(6, 1)]  # the west side of the traffic circle
    pts = lane.sample(1.0)
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert np.all(gaps[:-1] == pytest.approx(1.0, abs=0.02)) and gaps[-1] <= 1.0 + 1e-9
    # Largest heading change per metre along the spline vs at a waypoint corner of the polyline.
    spline_turn = _turning(pts).max()
    corner_turn = _turning(lane.waypoints_en).max()
    assert spline_turn < np.radians(8)
    assert spline_turn < corner_turn / 4


def test_catmull_rom_reproduces_a_circle() -> None:
    theta = np.linspace(0, np.pi, 10)
    pts = np.stack([30 * np.cos(theta), 30 * np.sin(theta)], axis=1)
    curve, knots = catmull_rom(pts)
    r = np.linalg.norm(curve, axis=1)
    assert np.abs(r[knots[1]:knots[-2]] - 30).max() < 0.05  # interior spans, 10 m chords


def test_projection_distance_along_and_lateral_sign() -> None:
    line = Polyline(np.array([[0.0, 0.0], [0.0, 10.0], [10.0, 10.0]]))  # north, then east
    p = line.project([1.0, 4.0])
    assert p.s == pytest.approx(4.0) and p.lateral == pytest.approx(1.0) and p.heading == pytest.approx(0.0)
    p = line.project([5.0, 12.0])
    assert p.s == pytest.approx(15.0) and p.lateral == pytest.approx(-2.0) and p.heading == pytest.approx(90.0)


def test_nearest_lane_and_offset(sample: RoadGraph) -> None:
    lane = sample.lanes[LaneId(3, 1)]
    s = 300.0
    foot = lane.curve.at(s)
    hd = np.radians(lane.curve.heading_at(s))
    right = np.array([np.cos(hd), -np.sin(hd)])  # heading clockwise from north -> right normal
    lid, proj = sample.nearest_lane(foot + 0.5 * right)
    assert lid == LaneId(3, 1)
    assert proj.s == pytest.approx(s, abs=0.05) and proj.lateral == pytest.approx(0.5, abs=0.01)


def test_successors_follow_exits(sample: RoadGraph) -> None:
    succ = sample.successors(LaneId(3, 1))
    assert [(str(x.exit.start), str(x.lane)) for x in succ] == [
        ("3.1.3", "13.1"), ("3.1.3", "13.2"), ("3.1.7", "10.1"), ("3.1.7", "10.2"), ("3.1.14", "9.1")]
    lane = sample.lanes[LaneId(3, 1)]
    assert succ[-1].s_from == pytest.approx(lane.length) and succ[-1].s_to == 0.0
    assert [str(x.lane) for x in sample.successors((3, 1), after_s=succ[2].s_from)] == ["10.1", "10.2", "9.1"]
    assert [str(x.lane) for x in sample.successors((12, 1))] == ["14.0"]  # into the parking zone


def test_lane_latlon_is_one_metre_apart(sample: RoadGraph) -> None:
    lat, lon = sample.lane_latlon((1, 2), spacing=1.0)
    en = sample.frame.to_en(lat, lon)
    gaps = np.linalg.norm(np.diff(en, axis=0), axis=1)
    assert np.abs(gaps[:-1] - 1.0).max() < 0.01
    first = sample.rndf.lane((1, 2)).waypoints[0]
    assert (lat[0], lon[0]) == pytest.approx((first.lat, first.lon), abs=1e-9)
