"""The demo modules' pure cores (manifests/demo.yaml runs them as processes)."""

from __future__ import annotations

import math

import pytest

from dexlaunch.demo import centerline, circle_pose, lane_lines
from topics.messages import TrackerConfidence


def test_circle_pose_drives_a_clockwise_circle() -> None:
    lat, lon, hdg, yaw = circle_pose(0.0, speed=5.0, radius=50.0, lat0=41.5, lon0=-81.6)
    assert (lat, lon, hdg) == (41.5, -81.6, 0.0)
    assert yaw == pytest.approx(math.degrees(5.0 / 50.0))
    quarter = (math.pi / 2) * 50.0 / 5.0
    lat, lon, hdg, _ = circle_pose(quarter, 5.0, 50.0, 41.5, -81.6)
    assert hdg == pytest.approx(90.0)  # heading east after a quarter turn to the right
    assert (lat - 41.5) * 111_320 == pytest.approx(50.0, rel=1e-6)
    assert lon > -81.6


def test_lane_lines_bend_with_the_turn_and_centerline_is_between() -> None:
    fits = lane_lines(yaw_rate_dps=math.degrees(0.1), speed=5.0, lane_width=3.6, wobble=0.0)
    assert [f.c for f in fits] == [-1.8, 1.8]
    assert all(f.a == pytest.approx(0.01) for f in fits)  # curvature 1/50 m, a = k/2
    mid, conf = centerline(fits)
    assert mid is not None and mid.c == pytest.approx(0.0) and conf == TrackerConfidence.HIGH
    assert centerline(fits[:1]) == (None, TrackerConfidence.LOW)
    assert centerline([]) == (None, TrackerConfidence.NONE)
