"""Texture Road Detector (6.3): where a row end is placed, and the confidence cues for paint and for
a boundary hardly rougher than the road."""

from __future__ import annotations

import numpy as np

from modules.detect_common.synthetic import GroundGrid, dexter_camera, render, two_lane_road
from modules.detect_common.texture import local_variance, road_mask
from modules.texture_road import TextureRoad, TextureRoadParams
from modules.texture_road.ends import (
    beyond_contrast,
    confidence_factor,
    measure_ends,
    outside_contrast,
    place_ends,
    weak_boundary_factor,
)
from topics.messages.lines import LinePosition

CAL = dexter_camera().calibration("front_center")
GRID = GroundGrid(CAL)


def _step_rows(rough: float, rng: np.random.Generator) -> tuple[np.ndarray, list]:
    """Smooth road (columns 0-39) next to rough ground (40-79), same mean: the boundary is the
    pixel edge at 39.5. Returns the log texture and each row's right end from the road mask."""
    gray = np.clip(100 + rng.normal(0, 2, (60, 80)) + np.where(np.arange(80) >= 40, rng.normal(0, rough, (60, 80)), 0),
                   0, 255).astype(np.uint8)
    tex = local_variance(gray, 7)
    seed = np.zeros(tex.shape, bool)
    seed[:, 5:30] = True
    mask, _ = road_mask(tex, seed, 1.0, 0.5, 0)
    ends = []
    for j in range(10, 50):
        b = int(np.flatnonzero(~mask[j, 20:])[0]) + 20 - 1
        ends.append((b + 0.5, j, 0, b))
    return tex, ends


def test_ends_are_placed_at_the_step_whatever_the_contrast() -> None:
    """The mask stops where the window first reads rough, by an amount that depends on how rough
    the outside is; the halfway crossing of the linear texture does not."""
    rng = np.random.default_rng(3)
    mask_end, placed = {}, {}
    for rough in (3.0, 40.0):
        tex, ends = _step_rows(rough, rng)
        m = measure_ends(ends, tex, +1, 7, 6)
        mask_end[rough] = float(np.median(m.edges))
        placed[rough] = float(np.median(place_ends(m, tex, refine=7, outset=0.0)[:, 0]))  # a window covers the ramp
    assert abs(mask_end[40.0] - mask_end[3.0]) >= 2.0, mask_end  # the bias a fixed outset would have to fix
    for rough, col in placed.items():
        assert abs(col - 39.5) <= 0.6, (rough, col)
    tex, ends = _step_rows(40.0, rng)
    m = measure_ends(ends, tex, +1, 7, 6)
    shifted = place_ends(m, tex, refine=0, outset=2.0)
    assert np.allclose(shifted[:, 0], m.edges + 2.0) and np.array_equal(shifted[:, 1], m.rows)


def test_confidence_factor() -> None:
    assert confidence_factor(1.0, 1.5, 3.5) == 1.0
    assert abs(confidence_factor(2.5, 1.5, 3.5) - 0.5) < 1e-9
    assert confidence_factor(4.0, 1.5, 3.5) == 0.0
    assert confidence_factor(float("nan"), 1.5, 3.5) == 1.0
    assert confidence_factor(9.0, 1.5, 0.0) == 1.0  # off


def test_weak_boundary_factor() -> None:
    assert weak_boundary_factor(0.3, 0.5, 1.0) == 0.0
    assert abs(weak_boundary_factor(0.75, 0.5, 1.0) - 0.5) < 1e-9
    assert weak_boundary_factor(2.0, 0.5, 1.0) == 1.0
    assert weak_boundary_factor(float("nan"), 0.5, 1.0) == 1.0
    assert weak_boundary_factor(0.0, 0.5, 0.5) == 1.0  # off


def test_outside_contrast_of_a_faint_and_a_clear_boundary() -> None:
    """Ground barely rougher than the road (a cracked road against its verge) keeps little or
    none of its confidence; grass next to smooth pavement keeps all of it. Ends at the step."""
    p = TextureRoadParams()
    factor = {}
    for rough in (1.0, 2.0, 8.0):  # noise added beyond the step at column 40, on a road of noise 2
        rng = np.random.default_rng(7)
        gray = np.clip(100 + rng.normal(0, 2, (60, 80))
                       + np.where(np.arange(80) >= 40, rng.normal(0, rough, (60, 80)), 0), 0, 255)
        tex = local_variance(gray.astype(np.uint8), 7)
        m = measure_ends([(39.5, j, 0, 39) for j in range(10, 50)], tex, +1, 7, 6)
        factor[rough] = weak_boundary_factor(outside_contrast(m), p.weak_zero, p.weak_full)
    assert factor[1.0] == 0.0 and 0.0 < factor[2.0] < 0.8 and factor[8.0] == 1.0, factor


def test_edges_on_paint_lose_confidence_edges_on_grass_keep_it() -> None:
    """Painted lines on asphalt bound a band far rougher than any ground texture (thesis 6.3:
    the detector does well 'when curbs and painted lines are not present')."""
    off = TextureRoadParams(contrast_zero=0.0)
    painted = render(two_lane_road(offset=-1.8, margin=3.0), GRID)  # paint, then 3 m of asphalt
    raw = TextureRoad(off).detect(painted, CAL).fits
    cued = TextureRoad().detect(painted, CAL).fits
    assert raw and max(f.strength for f in raw) >= 0.5
    assert cued and max(f.strength for f in cued) <= 0.2
    grass = render(two_lane_road(offset=-1.8, paint=(), margin=0.0), GRID)
    raw_r = [f for f in TextureRoad(off).detect(grass, CAL).fits if f.position is LinePosition.RIGHT]
    cued_r = [f for f in TextureRoad().detect(grass, CAL).fits if f.position is LinePosition.RIGHT]
    assert raw_r and cued_r and cued_r[0].strength >= 0.6 * raw_r[0].strength


def test_contrast_beyond_paint_and_grass() -> None:
    """The measure itself: the band beyond a stripe reads rougher than grass does."""
    rng = np.random.default_rng(5)
    tex_grass, ends = _step_rows(6.0, rng)
    grass = beyond_contrast(measure_ends(ends, tex_grass, +1, 7, 6))
    gray = np.clip(100 + rng.normal(0, 2, (60, 80)), 0, 255)
    gray[:, 42:50] = 220  # a painted stripe on the same road (8 px: near the camera)
    tex = local_variance(gray.astype(np.uint8), 7)
    stripe_ends = [(38.5, j, 0, 38) for j in range(10, 50)]
    paint = beyond_contrast(measure_ends(stripe_ends, tex, +1, 7, 6))
    assert 0.5 < grass < 3.0 and paint > grass + 1.0, (grass, paint)


def test_on_hal_sim_plumbrook_and_nqe() -> None:
    """hal.sim, 20 frames each (the 200-frame figures are in docs/detectors.md): within the goal
    on plumbrook's unpainted road; on nqe (paint, curbs: its weak case) no line above 0.6."""
    from tests.detectors.simdrive import camera_eval

    works = camera_eval("texture_road", "plumbrook", 20)
    assert works["median_m"] <= 0.10 and works["p95_m"] <= 0.25 and works["frames_with_a_true_line"] >= 0.3, works
    weak = camera_eval("texture_road", "nqe", 20)
    assert weak["confidence"]["max"] <= 0.6, weak
    assert works["confidence"]["p90"] >= weak["confidence"]["p90"] + 0.3, (works, weak)
