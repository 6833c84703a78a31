"""Accuracy on synthetic drives where each detector should work, and confidence where the
thesis says it is weak (issue 9 acceptance; the full 200-frame figures come from
`python -m modules.detect_common.sim_eval` and are in docs/detectors.md).

Goal where a detector works: lateral error at 5-20 m <= 10 cm median and <= 25 cm p95.
"""

from __future__ import annotations

import pytest

from modules.detect_common.sim_eval import evaluate_camera, evaluate_lidar

FRAMES = 20


@pytest.mark.parametrize(("detector", "scene"), [
    ("rake_edge", "nqe"), ("edge_crawler", "plumbrook"), ("color_roadbed", "plumbrook"), ("side_camera", "plumbrook"),
])
def test_meets_the_goal_where_it_works(detector: str, scene: str) -> None:
    r = evaluate_camera(detector, scene, FRAMES)
    assert r["median_m"] <= 0.10 and r["p95_m"] <= 0.25, r
    assert r["false_per_frame"] <= 0.2, r
    assert max(r["found"].values()) >= 0.9, r  # it finds its line(s) in nearly every frame


def test_texture_road_on_plumbrook_as_measured() -> None:
    """Texture is below the goal's p95 (the far road reads rough; docs/detectors.md)."""
    r = evaluate_camera("texture_road", "plumbrook", FRAMES)
    assert r["median_m"] <= 0.10 and r["p95_m"] <= 0.35, r


def test_lidar_meets_the_goal_on_curbs() -> None:
    r = evaluate_lidar("nqe_curbs", FRAMES)
    assert r["median_m"] <= 0.10 and r["p95_m"] <= 0.25 and r["false_per_frame"] == 0, r
    assert min(r["found"].values()) >= 0.85 and len(r["found"]) == 3  # all three once enough road is covered


@pytest.mark.parametrize(("detector", "scene", "limit"), [
    ("color_roadbed", "wide", 0.3), ("color_roadbed", "paved_border", 0.3), ("texture_road", "paved_border", 0.6),
])
def test_no_high_confidence_where_it_is_weak(detector: str, scene: str, limit: float) -> None:
    r = evaluate_camera(detector, scene, FRAMES)
    assert r["confidence_max"] <= limit, r


def test_lidar_without_curbs_is_not_confident() -> None:
    assert evaluate_lidar("no_curbs", FRAMES)["confidence_max"] <= 0.5
