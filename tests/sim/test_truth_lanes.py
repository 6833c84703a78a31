"""True lane fits in the car's local frame (dex/truth/lanes)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hal.sim.truth_lanes import TrueLaneTracker
from tests.sim.worlds import straight_world


def test_straight_lane_fits(tmp_path: Path) -> None:
    world = straight_world(tmp_path, "nqe", start={"s": 20.0, "lateral": 0.4})
    e, n, h = world.start_pose()
    lanes = TrueLaneTracker(world).lanes(5, e, n, h)
    c = lanes.centerline
    assert c is not None and c.c == pytest.approx(-0.4, abs=0.01) and abs(c.a) < 1e-4 and abs(c.b) < 1e-3
    left, right = lanes.lines
    assert left.c == pytest.approx(-0.4 - 1.8, abs=0.01) and right.c == pytest.approx(-0.4 + 1.8, abs=0.01)
    assert left.valid_length > 35.0 and lanes.lane_width == pytest.approx(3.6)
    turned = TrueLaneTracker(world).lanes(5, e, n, (h + 10.0) % 360)  # heading 10 deg right of the road
    assert turned.centerline.b == pytest.approx(-0.176, abs=0.01)  # the road runs off to the left
