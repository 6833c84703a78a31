"""Side Camera Road Detector (6.4): the measured texture levels, column growth, the brightness
placement and gate, and what it reports with its seed off the road."""

from __future__ import annotations

import numpy as np

from modules.detect_common.synthetic import GroundGrid, render, side_camera, two_lane_road
from modules.side_camera import SideCamera, SideCameraParams
from modules.side_camera.columns import (
    column_tops,
    level_share,
    measure_levels,
    refine_tops,
    road_share,
    step_tops,
)
from modules.side_camera.core import texture_of

CAL = side_camera(left=False).calibration("side_right")


def test_levels_are_measured_from_the_frame_and_none_off_the_road() -> None:
    rng = np.random.default_rng(0)
    tex = np.where(np.arange(60)[:, None] < 30, 6.5, 4.5) + rng.normal(0, 0.1, (60, 40))
    seed = np.zeros(tex.shape, bool)
    seed[50:55, 10:20] = True
    lv = measure_levels(tex, seed)
    assert lv is not None and abs(lv.road - 4.5) < 0.1 and abs(lv.outside - 6.5) < 0.1 and lv.contrast > 10
    off = np.zeros(tex.shape, bool)
    off[5:10, 10:20] = True  # the seed on the rough side: no road level below the split
    lv_off = measure_levels(tex, off)
    assert lv_off is not None and lv_off.contrast == 0.0
    assert measure_levels(tex, np.zeros(tex.shape, bool)) is None


def test_normalised_texture_is_the_same_in_a_shadow() -> None:
    rng = np.random.default_rng(4)
    sunlit = 140 + rng.normal(0, 12, (60, 80))
    img = np.clip(np.vstack([sunlit, sunlit * 0.5]), 0, 255).astype(np.uint8)  # the lower half shaded
    for kind, same in (("normalised", True), ("variance", False)):
        tex = texture_of(img, 7, kind)
        gap = abs(float(np.median(tex[10:50])) - float(np.median(tex[70:110])))
        assert (gap < 0.1) is same, (kind, gap)  # variance: 2 ln 2 = 1.39 lower in the shade


def test_road_share_runs_between_the_levels() -> None:
    lv = measure_levels(np.array([[4.0, 4.0, 4.0, 8.0, 8.0, 8.0]] * 4), np.array([[True, True, True, False, False, False]] * 4))
    assert lv is not None
    share = road_share(np.array([4.0, 5.0, 6.0, 7.0, 8.0]), lv)
    assert np.allclose(share, [1.0, 0.75, 0.5, 0.25, 0.0])
    assert np.allclose(road_share(np.array([6.0, 7.0]), lv, split=0.75), [0.75, 0.5])  # half road at 7


def test_column_stops_at_the_boundary_not_at_a_hole() -> None:
    h = 40
    share = np.zeros((h, 3))
    share[20:, :] = 1.0  # road below row 20 (the boundary is the edge at 19.5)
    share[30:33, 0] = 0.0  # a 3-row rough blotch inside the road, column 0
    share[0:, 2] = 1.0  # column 2: road to the top, no boundary
    top = column_tops(share, np.arange(3), min_boundary=4.0, refine=0)
    assert top[0] == 19.5 and top[1] == 19.5 and np.isnan(top[2])
    share[h - 3:, 1] = 0.0  # a blotch at the bottom is stepped over like any other
    assert column_tops(share, np.array([1]), 4.0, 0)[0] == 19.5
    share[h - 6:, 1] = 0.0  # a column starting on more than min_boundary px of outside has no top
    assert np.isnan(column_tops(share, np.array([1]), 4.0, 0)[0])


def test_tops_are_placed_by_area_and_by_the_best_step() -> None:
    col = np.ones((40, 1))
    col[:18, 0] = 0.0
    col[18, 0] = 0.25  # road from row 19 (edge 18.5) and a quarter of row 18: the edge at 18.25
    assert np.isclose(refine_tops(col, np.array([19.5]), 3)[0], 18.25)
    # The step fit finds the edge 10 px beyond a texture top far inside the road.
    assert step_tops((col > 0.5).astype(float), np.array([29.5]), above=16, below=4)[0] == 18.5
    assert np.allclose(level_share(np.array([130.0, 93.5, 57.0, 20.0]), 130.0, 57.0), [1.0, 0.5, 0.0, 0.0])


def test_nothing_reported_when_the_seed_is_off_the_road() -> None:
    rng = np.random.default_rng(1)
    grass = np.clip(80 + rng.normal(0, 25, (480, 640, 3)), 0, 255).astype(np.uint8)  # no road in view
    det = SideCamera(SideCameraParams(side="right")).detect(grass, CAL)
    assert det.fits == []


def _ramped(rows_road: int, ramp: int, strip=(45.0, 110.0, 70.0), shade: float = 1.0) -> np.ndarray:
    """Bottom `rows_road` rows smooth grey road (BGR 130) turning over `ramp` rows into a smooth
    strip of colour `strip`, rough ground above from row 150 (as hal.sim's quad: the grass strip
    before a sidewalk reads smooth at that range, and a gradual edge makes no variance ridge).
    The road's lowest 100 rows are darkened by `shade` (a tree's shadow over the seed)."""
    rng = np.random.default_rng(2)
    img = np.repeat(np.kron(60 + rng.normal(0, 40, (120, 160)), np.ones((4, 4)))[:, :, None], 3, axis=2)
    j = np.arange(150, 480)[:, None, None]
    t = np.clip((j - (480 - rows_road - ramp)) / ramp, 0, 1)  # 0 strip .. 1 road
    img[150:] = np.asarray(strip) * (1 - t) + 130.0 * t + rng.normal(0, 3, (330, 640, 1))
    img[380:] *= shade
    return np.clip(img, 0, 255).astype(np.uint8)


def test_the_gate_stops_at_a_surface_change() -> None:
    img = _ramped(200, 80)  # road to full row 280, turning green to 200; smooth strip to 150
    on = SideCamera(SideCameraParams(side="right")).detect(img, CAL).points[:, 1]
    off = SideCamera(SideCameraParams(side="right", gate_band=0.0, level_plane="")).detect(img, CAL).points[:, 1]
    assert on.size > 20 and 200 < float(np.median(on)) < 285, np.median(on)
    assert off.size == 0 or float(np.median(off)) < 170, np.median(off)  # texture alone runs on


def test_the_gate_does_not_stop_at_a_shadow_edge() -> None:
    """The same view with the seed in a shadow (light x0.55 below row 380): the chromaticity gate
    and the normalised texture see one road; a brightness gate stops at the shadow's edge."""
    img = _ramped(200, 80, shade=0.55)
    chroma = SideCamera(SideCameraParams(side="right")).detect(img, CAL).points[:, 1]
    blue = SideCamera(SideCameraParams(side="right", gate_plane="blue")).detect(img, CAL).points[:, 1]
    assert chroma.size > 20 and 200 < float(np.median(chroma)) < 285, np.median(chroma)
    assert blue.size == 0 or float(np.median(blue)) > 340, np.median(blue)


def test_brightness_places_the_edge_on_an_overgrown_road() -> None:
    """hal.sim plumbrook-like: rough blotches in the road near its edge pull the texture top
    inside; the brightness step (road 130 -> shoulder 60) puts it back at the edge."""
    rng = np.random.default_rng(3)
    img = np.clip(60 + rng.normal(0, 40, (480, 640)), 0, 255)
    img[240:] = 130 + rng.normal(0, 4, (240, 640))
    for j in range(244, 268, 6):  # dark tufts within 30 px inside the edge
        for i in range(0, 640, 24):
            img[j: j + 3, i + (j % 12): i + (j % 12) + 3] = 60
    img = np.repeat(np.clip(img, 0, 255).astype(np.uint8)[:, :, None], 3, axis=2)
    on = SideCamera(SideCameraParams(side="right")).detect(img, CAL)
    off = SideCamera(SideCameraParams(side="right", level_plane="", gate_band=0.0, outset=0.0)).detect(img, CAL)
    assert abs(float(np.median(on.points[:, 1])) - 240) < 4
    assert float(np.median(off.points[:, 1])) > float(np.median(on.points[:, 1]))


def test_synthetic_side_view_edge_within_10_cm() -> None:
    road = two_lane_road(offset=-1.8, paint=(), margin=0.0)
    det = SideCamera(SideCameraParams(side="right")).detect(render(road, GroundGrid(CAL)), CAL)
    assert len(det.fits) == 1
    f = det.fits[0]
    y = np.linspace(max(f.start, 0.0), f.valid_length, 6)
    assert np.abs(f.x_at(y) - road.right.x_at(y)).max() < 0.10
