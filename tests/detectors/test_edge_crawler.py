"""Edge Crawler (thesis 7): curve extraction, breakup, local fit, expectation, confidence."""

from __future__ import annotations

import cv2
import numpy as np

from modules.detect_common.evaluate import found_lines
from modules.detect_common.synthetic import GroundGrid, dexter_camera, render, two_lane_road
from modules.edge_crawler import EdgeCrawler, EdgeCrawlerParams
from modules.edge_crawler.breakup import break_up, chord_distance, fit_mse, thin_centreline
from modules.edge_crawler.curves import extract_curves
from modules.lanegeom import Fit, to_line_fit
from topics.messages.lines import RoadContext

CAL = dexter_camera().calibration("front_center")
GRID = GroundGrid(CAL)


def test_closed_and_open_curves() -> None:
    img = np.zeros((120, 160), np.uint8)
    cv2.rectangle(img, (20, 20), (60, 50), 255, -1)  # a filled block: one closed outline
    cv2.line(img, (100, 110), (150, 10), 255, 3)  # a bar: its two long sides
    curves = extract_curves(img, "gray", 40, 100, 400)
    # Canny outlines both shapes; each outline is a closed loop (a hole inside in RETR_CCOMP).
    boxes = [(c.closed, *c.pixels.min(axis=0), *c.pixels.max(axis=0)) for c in curves]
    assert any(cl and 18 <= x0 <= 21 and 18 <= y0 <= 21 and 59 <= x1 <= 62 and 49 <= y1 <= 52
               for cl, x0, y0, x1, y1 in boxes), boxes
    open_img = np.zeros((120, 160), np.uint8)
    open_img[:, 80:] = 200  # a step edge running off the image: an open curve
    step = extract_curves(open_img, "gray", 40, 100, 400)
    assert step and not any(c.closed for c in step)
    assert all(0 < c.strength <= 1 for c in curves)
    # Each curve's pixels are listed once.
    for c in curves:
        assert len({(int(i), int(j)) for i, j in c.pixels}) == len(c.pixels)


def test_breakup_splits_an_l_at_its_corner() -> None:
    leg1 = np.column_stack([np.full(40, 10), np.arange(10, 50)])
    leg2 = np.column_stack([np.arange(11, 51), np.full(40, 49)])
    kept, dropped = break_up(np.vstack([leg1, leg2]), mse_cutoff=0.5, chord_cutoff=1.5, min_length=8)
    assert len(kept) == 2 and not dropped
    corner = {tuple(kept[0][-1]), tuple(kept[1][0])}
    assert (10, 49) in corner or (11, 49) in corner
    # A straight curve is accepted whole; a tiny piece is discarded.
    line = np.column_stack([np.arange(30), np.arange(30) // 3])
    assert len(break_up(line, 0.5, 1.5, 8)[0]) == 1
    kept, dropped = break_up(line[:5], 0.5, 1.5, 8)
    assert kept == [] and len(dropped) == 1
    assert chord_distance(line).max() < 1.0 and fit_mse(line) < 0.5


def test_thin_closed_outline_becomes_its_centre_line() -> None:
    outline = np.array([[10, j] for j in range(20, 40)] + [[12, j] for j in range(39, 19, -1)])
    centre = thin_centreline(outline, 4.0)
    assert centre is not None and np.all(centre[:, 0] == 11) and len(centre) == 20
    assert thin_centreline(outline * 5, 4.0) is None  # a wide loop stays a loop


def test_finds_painted_lines_with_valid_length_and_confidence() -> None:
    road = two_lane_road(offset=-1.8)
    det = EdgeCrawler().detect(render(road, GRID), CAL)
    # The ego lane's lines; the far-left edge line is seen only beyond 13 m by this lens.
    assert found_lines(det.fits, road.truth_lines()[1:]) == [True, True]
    for f in det.fits:
        assert 0.0 <= f.strength <= 1.0 and f.start <= f.valid_length
        assert to_line_fit(f).kind == "edge" and f.sources == {"edge_crawler"}
    counts = det.counts()
    assert counts  # the shoulders' grass gives curves the filters remove


def test_straight_context_gives_first_order_fits() -> None:
    road = two_lane_road(curvature=0.002, offset=-1.8)
    img = render(road, GRID)
    det = EdgeCrawler().detect(img, CAL, RoadContext(stamp=0, straight=True))
    assert det.fits and all(f.a == 0.0 for f in det.fits)
    assert any(f.a != 0.0 for f in EdgeCrawler().detect(img, CAL).fits)


def test_expectation_filter_removes_lines_far_from_the_prediction() -> None:
    road = two_lane_road(offset=-1.8)
    img = render(road, GRID)
    far = RoadContext(stamp=0, predicted_lines=[to_line_fit(Fit(0, 0, 30.0, valid_length=40))])
    det = EdgeCrawler().detect(img, CAL, far)
    assert not det.fits and det.counts()["expectation"] > 0
    near = RoadContext(stamp=0, predicted_lines=[to_line_fit(t) for t in road.truth_lines()])
    assert found_lines(EdgeCrawler().detect(img, CAL, near).fits, road.truth_lines()[1:]) == [True, True]


def test_confidence_weights_and_nearness_penalty() -> None:
    road = two_lane_road(offset=-1.8)
    img = render(road, GRID)
    base = EdgeCrawler().detect(img, CAL).fits
    harsh = EdgeCrawler(EdgeCrawlerParams(w_near=5.0, near_free=0.0)).detect(img, CAL).fits
    assert max(f.strength for f in harsh) < max(f.strength for f in base)
    zero = EdgeCrawler(EdgeCrawlerParams(w_strength=0, w_length=0)).detect(img, CAL).fits
    assert all(f.strength == 0.0 for f in zero)


def test_lean_fit_matches_lanegeom_polyfit() -> None:
    from modules.edge_crawler.localfit import fit_x_of_y
    from modules.lanegeom import polyfit_xy

    rng = np.random.default_rng(0)
    y = rng.uniform(5, 30, 50)
    x = 0.01 * y * y - 0.2 * y + 1 + rng.normal(0, 0.1, 50)
    for order in (1, 2):
        coeffs, mse = fit_x_of_y(x, y, order)
        ref = polyfit_xy(x, y, order)
        assert np.allclose(coeffs, ref, atol=1e-9)
        assert abs(mse - np.mean((x - np.polyval(ref, y)) ** 2)) < 1e-9
    assert fit_x_of_y(x, np.full_like(y, 7.0), 2) is None  # no spread in y: across the road


def test_batch_fit_matches_single_fits() -> None:
    from modules.edge_crawler.localfit import batch_fit_x_of_y, fit_x_of_y

    rng = np.random.default_rng(1)
    sets, orders = [], []
    for k in range(20):
        y = rng.uniform(5, 5 + rng.uniform(1, 30), rng.integers(3, 40))
        x = rng.normal(0, 0.01) * y * y + rng.normal(0, 0.2) * y + rng.normal(0, 3) + rng.normal(0, 0.05, y.size)
        sets.append(np.column_stack([x, y]))
        orders.append(1 + k % 2)
    sets.append(np.column_stack([np.arange(5.0), np.full(5, 9.0)]))  # no spread in y
    orders.append(2)
    coeffs, mse, ok = batch_fit_x_of_y(sets, np.array(orders))
    assert ok.tolist() == [True] * 20 + [False]
    for k in range(20):
        ref, ref_mse = fit_x_of_y(sets[k][:, 0], sets[k][:, 1], orders[k])
        assert np.allclose(coeffs[k], ref, atol=1e-7) and abs(mse[k] - ref_mse) < 1e-9
