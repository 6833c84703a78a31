"""Color Roadbed (6.2), Texture Road (6.3) and Side Camera (6.4): road edges from regions."""

from __future__ import annotations

import numpy as np

from modules.color_roadbed import ColorRoadbed, ColorRoadbedParams
from modules.detect_common.endpoints import consistent_endpoints
from modules.detect_common.evaluate import lateral_errors
from modules.detect_common.synthetic import (
    GroundGrid,
    dexter_camera,
    render,
    side_camera,
    two_lane_road,
)
from modules.detect_common.texture import local_variance
from modules.side_camera import SideCamera, SideCameraParams
from modules.texture_road import TextureRoad
from topics.messages.lines import LineKind, LinePosition, RoadContext

CAL = dexter_camera().calibration("front_center")
GRID = GroundGrid(CAL)
ROAD = two_lane_road(offset=-1.8, paint=(), margin=0.0)  # paved, unpainted (plumbrook)
CTX = RoadContext(stamp=0, lane_width=3.6, num_lanes=2)


def close_to(fits, truth, tol: float) -> bool:
    return any(e.size >= 3 and np.abs(e).max() <= tol for e in (lateral_errors(f, truth) for f in fits))


def test_endpoint_filter_drops_outliers() -> None:
    x = np.array([1.0, 1.05, 1.1, 3.0, 1.2, 1.25, np.nan, 1.3])
    keep = consistent_endpoints(x, window=5, max_jump=0.5)
    assert keep.tolist() == [True, True, True, False, True, True, False, True]


def test_color_roadbed_finds_both_road_edges_as_curbs() -> None:
    det = ColorRoadbed().detect(render(ROAD, GRID), CAL, CTX)
    assert close_to(det.fits, ROAD.left, 0.3) and close_to(det.fits, ROAD.right, 0.3)
    assert {f.position for f in det.fits} == {LinePosition.LEFT_CURB, LinePosition.RIGHT_CURB}
    assert all(f.kind is LineKind.ROAD_EDGE for f in det.fits)


def test_color_roadbed_modes_and_learned_target() -> None:
    img = render(ROAD, GRID)
    core = ColorRoadbed()
    core.detect(img, CAL, CTX)
    assert abs(core.target - 92) < 12  # the asphalt's blue plane, learned down the centreline
    # Asphalt is brighter than grass in the blue plane: "max" works, "min" finds the grass.
    bright = ColorRoadbed(ColorRoadbedParams(mode="max")).detect(img, CAL, CTX)
    assert close_to([f for f in bright.fits if f.position is LinePosition.RIGHT_CURB], ROAD.right, 0.3)
    dark = ColorRoadbed(ColorRoadbedParams(mode="min")).detect(img, CAL, CTX)
    # Its windows lie on the grass right of the road: no right road edge (the grass window's
    # left end may find the same boundary, as a left curb).
    assert not close_to([f for f in dark.fits if f.position is LinePosition.RIGHT_CURB], ROAD.right, 0.3)


def test_texture_measure_separates_grass_from_asphalt() -> None:
    img = render(ROAD, GRID)
    tex = local_variance(img[:, :, 1], 7)
    xy = GRID.xy
    road = np.abs(xy[..., 0] + 1.8) < 2.0
    grass = xy[..., 0] > 3.0
    assert np.median(tex[road & (xy[..., 1] < 15)]) + 1.0 < np.median(tex[grass & (xy[..., 1] < 15)])


def test_texture_road_finds_the_right_edge() -> None:
    det = TextureRoad().detect(render(ROAD, GRID), CAL)
    assert close_to(det.fits, ROAD.right, 0.4)  # the far road reads rougher: see docs/detectors.md
    assert all(f.kind is LineKind.ROAD_EDGE for f in det.fits)


def test_side_camera_single_fit_on_its_side() -> None:
    cal = side_camera(left=False).calibration("side_right")
    det = SideCamera(SideCameraParams(side="right")).detect(render(ROAD, GroundGrid(cal)), cal)
    assert len(det.fits) == 1 and det.fits[0].position is LinePosition.RIGHT
    f = det.fits[0]
    y = np.linspace(max(f.start, 0.0), f.valid_length, 6)  # beside the vehicle, where it looked
    assert f.valid_length > 2.0 and np.abs(f.x_at(y) - ROAD.right.x_at(y)).max() < 0.15
