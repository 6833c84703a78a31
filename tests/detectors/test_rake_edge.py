"""Rake Edge Detector (thesis 6.1): 1-D edges, the paint shape test, seeded RANSAC, top two."""

from __future__ import annotations

import numpy as np

from modules.detect_common.evaluate import found_lines
from modules.detect_common.synthetic import GroundGrid, dexter_camera, render, two_lane_road
from modules.lanegeom import Fit, to_line_fit
from modules.rake_edge import RakeEdge, RakeEdgeParams
from modules.rake_edge.scan import paint_pairs, row_edges
from topics.messages.lines import LineKind, LinePosition, RoadContext

CAL = dexter_camera().calibration("front_center")
GRID = GroundGrid(CAL)


def test_row_edges_and_paint_shape_test() -> None:
    img = np.full((3, 100), 60, np.uint8)
    img[1, 40:46] = 200  # a 6 px bright stripe
    img[1, 70:] = 150  # a plain step
    r, col, g = row_edges(img, np.array([1]), threshold=10)
    assert r.tolist() == [0, 0, 0]
    assert np.allclose(col, [39.5, 45.5, 69.5], atol=0.6) and g.tolist()[0] > 0 > g.tolist()[1]
    centres = paint_pairs(r, col, g, np.array([3.0]), np.array([10.0]))
    assert centres.shape == (1, 2) and abs(centres[0, 1] - 42.5) < 0.6
    assert paint_pairs(r, col, g, np.array([8.0]), np.array([10.0])).size == 0  # too narrow for paint


def test_finds_ego_lines_as_paint_on_each_side() -> None:
    road = two_lane_road(offset=-1.8)
    det = RakeEdge().detect(render(road, GRID), CAL)
    assert found_lines(det.fits, road.truth_lines()[1:]) == [True, True]
    left = [f for f in det.fits if f.position is LinePosition.LEFT]
    right = [f for f in det.fits if f.position is LinePosition.RIGHT]
    assert 1 <= len(left) <= 2 and 1 <= len(right) <= 2  # the top two distinct fits per side
    assert all(f.kind is LineKind.PAINT for f in det.fits if abs(f.c - 1.8) < 0.2 or abs(f.c + 1.8) < 0.2)
    assert len(det.points) > 50


def test_consistency_over_time_raises_confidence() -> None:
    road = two_lane_road(offset=-1.8)
    rake = RakeEdge()
    first = rake.detect(render(road, GRID, 0), CAL)
    second = rake.detect(render(road, GRID, 1), CAL)
    best = lambda d: max(f.strength for f in d.fits if abs(f.c - 1.8) < 0.2)  # noqa: E731
    assert best(second) > best(first)
    moved = rake.detect(render(two_lane_road(offset=-0.3), GRID, 2), CAL)  # lines jumped 1.5 m
    assert max(f.strength for f in moved.fits) < best(second)


def test_seeded_candidate_wins_and_runs_without_context() -> None:
    road = two_lane_road(offset=-1.8)
    img = render(road, GRID)
    truth = road.truth_lines()[2]
    ctx = RoadContext(stamp=0, predicted_lines=[to_line_fit(Fit(truth.a, truth.b, truth.c, valid_length=40))])
    det = RakeEdge(RakeEdgeParams(ransac={"hypotheses": 1})).detect(img, CAL, ctx)
    right = [f for f in det.fits if f.position is LinePosition.RIGHT]
    assert right and abs(right[0].c - truth.c) < 0.1  # one random draw: the seed carried it
    assert RakeEdge().detect(np.zeros((480, 640, 3), np.uint8), CAL).fits == []
