"""The evaluation on hal.sim's presets, in short: the Rake Edge on nqe and the LIDAR on nqe's
curbs find true lines within the goal (the 200-frame run is `python -m tests.detectors.simdrive`)."""

from __future__ import annotations

import numpy as np

from hal.sim.detector_score import Score, polyline_distance, polyline_distances, to_local
from modules.lanegeom import Fit
from tests.detectors.simdrive import camera_eval, lidar_eval


def test_local_frame_and_polyline_distance() -> None:
    # Facing east (90 deg): a point 10 m east is 10 m ahead; one 2 m south is 2 m to the right.
    assert np.allclose(to_local(np.array([[10.0, 0.0], [0.0, -2.0]]), 0.0, 0.0, 90.0), [[0, 10], [2, 0]])
    line = np.array([[0.0, 0.0], [0.0, 10.0]])
    assert np.allclose(polyline_distance(np.array([[1.0, 5.0], [0.0, 12.0]]), line), [1.0, 2.0])
    s = Score()
    dense = np.column_stack([np.zeros(51), np.linspace(0.0, 50.0, 51)])
    s.add([Fit(0, 0, 0.2, valid_length=30), Fit(0, 0, 3.0, valid_length=30)], [dense])
    assert s.summary()["false_per_frame"] == 1.0 and abs(s.summary()["median_m"] - 0.2) < 1e-9


def test_polyline_distances_of_several_lines_match_a_dense_sampling() -> None:
    rng = np.random.default_rng(3)
    lines = [np.cumsum(rng.normal(0, 1, (n, 2)), axis=0) for n in (2, 5, 9)]
    pts = rng.normal(0, 3, (7, 2))
    got = polyline_distances(pts, lines)
    for j, ln in enumerate(lines):
        u = np.linspace(0, 1, 2001)[:, None]
        dense = np.vstack([a + u * (b - a) for a, b in zip(ln[:-1], ln[1:], strict=True)])
        brute = np.hypot(*(pts[:, None, :] - dense[None]).transpose(2, 0, 1)).min(axis=1)
        assert np.allclose(got[:, j], brute, atol=2e-3)


def test_rake_edge_on_nqe() -> None:
    r = camera_eval("rake_edge", "nqe", 10)
    assert r["median_m"] <= 0.10 and r["p95_m"] <= 0.25 and r["false_per_frame"] <= 0.2, r


def test_lidar_on_nqe_curbs() -> None:
    r = lidar_eval("nqe", 20)
    assert r["median_m"] <= 0.10 and r["frames_with_a_true_line"] >= 0.8, r


def test_pavement_edge_lies_inside_the_overgrown_lane_edge() -> None:
    """The region detectors' truth: on plumbrook the visible pavement edge is within
    `edge_ragged` inside the lane edge; inner edges (between lanes) are the lane edges."""
    from hal.sim.detector_score import pavement_edges
    from hal.sim.ground_cache import load_ground
    from hal.sim.scenario import load_scenario
    from hal.sim.world import World
    from tests.detectors.simdrive import SCENARIOS

    world = World(load_scenario(SCENARIOS / "plumbrook.yaml"))
    edges = pavement_edges(world, load_ground(world))
    lane = next(iter(world.lanes.values()))
    left, right = lane.edges()
    vis_left, vis_right = edges[0], edges[1]
    inward = np.hypot(*(vis_right - right).T)[~lane.right_inner]
    ragged = lane.preset.edge_ragged
    assert 0.02 < float(np.median(inward)) < ragged + 0.1
    assert np.allclose(vis_left[lane.left_inner], left[lane.left_inner])
    # Inward: nearer the lane's centre line than the lane edge is.
    c = lane.points[~lane.right_inner]
    assert np.median(np.hypot(*(vis_right[~lane.right_inner] - c).T)) < np.median(np.hypot(*(right[~lane.right_inner] - c).T))
