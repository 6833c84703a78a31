"""Color Roadbed (thesis 6.2): each window end to the row's own boundary, and the cues that
lower confidence where the method is not valid (a band beyond the end, a road wider than the
window)."""

from __future__ import annotations

import numpy as np

from modules.color_roadbed import ColorRoadbed, ColorRoadbedParams
from modules.color_roadbed.ends import road_beyond, step_ends
from modules.detect_common.evaluate import lateral_errors
from modules.detect_common.synthetic import GroundGrid, dexter_camera, render, two_lane_road
from modules.lanegeom import Fit
from topics.messages.lines import LinePosition, RoadContext

CAL = dexter_camera().calibration("front_center")
GRID = GroundGrid(CAL)
ROAD = two_lane_road(offset=-1.8, paint=(), margin=0.0)  # paved, unpainted, 7.2 m
CTX = RoadContext(stamp=0, lane_width=3.6, num_lanes=2)


def test_step_ends_finds_the_boundary_near_the_window_end() -> None:
    # Road (5) up to column 12, grass (60) from there; the window ended 4 px out, at 15.5.
    prof = np.where(np.arange(30) < 12, 5.0, 60.0)[None, :].repeat(2, axis=0)
    ends, lo, hi = step_ends(prof, np.array([15.5, 15.5]), np.array([1.0, 1.0]), np.array([4.0, 3.0]))
    assert ends[0] == 11.5 and lo[0] == 5.0 and hi[0] == 60.0  # found 4 px in
    assert ends[1] != 11.5  # 3 px do not reach it
    # Leftward ends the same way: grass up to 7, road from 8.
    prof_l = np.where(np.arange(30) < 8, 60.0, 5.0)[None, :]
    ends, lo, hi = step_ends(prof_l, np.array([4.5]), np.array([-1.0]), np.array([5.0]))
    assert ends[0] == 7.5 and hi[0] - lo[0] == 55.0


def test_step_ends_without_contrast_keeps_the_end() -> None:
    prof = np.full((1, 30), 20.0)
    ends, lo, hi = step_ends(prof, np.array([10.5]), np.array([1.0]), np.array([4.0]))
    assert ends[0] == 10.5 and hi[0] - lo[0] == 0.0
    # Outside lower than inside is no road edge either.
    prof = np.where(np.arange(30) < 12, 60.0, 5.0)[None, :]
    assert step_ends(prof, np.array([11.5]), np.array([1.0]), np.array([4.0]))[0][0] == 11.5


def test_road_beyond_flags_a_band_not_a_shoulder() -> None:
    # Row 0: road to 9, a 4 px band, window-like again from 14. Row 1: road, then shoulder.
    col = np.arange(40)
    band = np.where((col >= 10) & (col < 14), 60.0, 5.0)
    shoulder = np.where(col >= 10, 60.0, 5.0)
    prof = np.vstack([band, shoulder])
    ends = np.array([9.5, 9.5])
    hit = road_beyond(prof, ends, np.ones(2), np.full(2, 30.0), np.full(2, 10.0), np.full(2, 3.0))
    assert hit.tolist() == [True, False]
    # Out of reach, or a run shorter than `run`, does not count.
    assert not road_beyond(prof[:1], ends[:1], np.ones(1), np.full(1, 30.0), np.array([5.0]), np.array([3.0]))[0]
    assert not road_beyond(prof[:1], ends[:1], np.ones(1), np.full(1, 30.0), np.array([10.0]), np.array([7.0]))[0]


def _worst(fits: list[Fit], truth: Fit, position: LinePosition) -> float:
    errs = [np.abs(lateral_errors(f, truth)).max() for f in fits if f.position is position]
    return min(errs) if errs else np.inf


def test_end_search_finds_a_road_narrower_than_expected() -> None:
    """Expected 5.2 m, visible 4 m: the window's own ends lie on the grass."""
    road = two_lane_road(lane=2.0, paint=(), margin=0.0)
    img = render(road, GRID)
    ctx = CTX.model_copy(update={"lane_width": 2.6})
    on = ColorRoadbed().detect(img, CAL, ctx)
    off = ColorRoadbed(ColorRoadbedParams(end_search=0.0, min_contrast=12.0)).detect(img, CAL, ctx)
    for truth, pos in ((road.left, LinePosition.LEFT_CURB), (road.right, LinePosition.RIGHT_CURB)):
        assert _worst(on.fits, truth, pos) < 0.2
    assert max(_worst(off.fits, road.left, LinePosition.LEFT_CURB),
               _worst(off.fits, road.right, LinePosition.RIGHT_CURB)) > 0.3


def test_a_road_wider_than_the_window_gets_no_confidence() -> None:
    """A 14 m road seen with a 7.2 m window (thesis 6.2: 'only valid if a reasonable estimate of
    the road width is available'): any edge found has road beyond the row's other end."""
    road = two_lane_road(offset=-3.0, lane=7.0, paint=(), margin=0.0)
    img = render(road, GRID)
    kept = ColorRoadbed(ColorRoadbedParams(lone_weight=0.0)).detect(img, CAL, CTX)
    lowered = ColorRoadbed().detect(img, CAL, CTX)
    assert len(kept.fits) == len(lowered.fits)
    for a, b in zip(kept.fits, lowered.fits, strict=True):
        assert b.strength <= 0.5 * a.strength + 1e-9


def test_a_sidewalk_band_beyond_the_end_lowers_confidence() -> None:
    """Thesis 6.2: not valid where the road is bordered by pavement or a sidewalk. In "min" mode
    the window lies on the dark grass between the road (right edge at -1 m) and a 1.8 m concrete
    strip from 0.5 m: its right end bounds a band (grass again beyond the strip), its left end
    the road, a region that does not end within reach."""
    road = two_lane_road(offset=-4.6, paint=(), margin=0.0, extra_edges=(Fit(0.0, 0.0, 1.4, valid_length=60.0),))
    img = render(road, GRID)
    params = {"mode": "min", "road_width": 1.2, "lone_weight": 0.0}
    plain = ColorRoadbed(ColorRoadbedParams(band_weight=0.0, **params)).detect(img, CAL, CTX)
    cued = ColorRoadbed(ColorRoadbedParams(**params)).detect(img, CAL, CTX)
    by_pos = {b.position: (a, b) for a, b in zip(plain.fits, cued.fits, strict=True)}
    a, b = by_pos[LinePosition.RIGHT_CURB]  # the strip's near edge
    assert abs(float(a.x_at(8.0)) - 0.5) < 0.2 and b.strength < 0.75 * a.strength
    a, b = by_pos[LinePosition.LEFT_CURB]  # the road's right edge
    assert abs(float(a.x_at(8.0)) + 1.0) < 0.2 and b.strength > 0.9 * a.strength


def test_an_end_whose_road_side_does_not_match_the_target_is_no_edge() -> None:
    """Target mode: |I - target| is about 0 on the road learned. A window end with 60 outside
    but 25 inside (a sidewalk next to grass, seen with a road target) is not a road edge."""
    col = np.arange(60)
    road = np.where((col >= 10) & (col < 40), 2.0, 60.0)
    strip = np.where((col >= 10) & (col < 40), 25.0, 60.0)
    v = np.vstack([road, strip])
    rows, k, wpx = np.array([30, 31]), np.array([10, 10]), np.array([30, 30])
    for max_inside, kept in ((15.0, [30]), (0.0, [30, 31])):
        core = ColorRoadbed(ColorRoadbedParams(max_inside=max_inside))
        left, right, _, _ = core._ends(v, rows, k, wpx, v[:, 10:40].mean(axis=1), 60, 7.2)
        assert left[:, 1].tolist() == kept and right[:, 1].tolist() == kept
