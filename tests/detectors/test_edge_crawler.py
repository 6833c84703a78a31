"""Edge Crawler (thesis 7): curve extraction, breakup, local fit, expectation, confidence."""

from __future__ import annotations

import cv2
import numpy as np

from modules.detect_common.evaluate import found_lines, lateral_errors
from modules.detect_common.synthetic import GroundGrid, Paint, dexter_camera, render, two_lane_road
from modules.edge_crawler import EdgeCrawler, EdgeCrawlerParams
from modules.edge_crawler.breakup import (
    break_up,
    chord_distance,
    fit_mse,
    thin_centreline,
    thin_centrelines,
)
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


def test_batched_centre_lines_are_the_single_ones() -> None:
    img = render(two_lane_road(), GRID, 3)
    ec = EdgeCrawler()
    loops = [c.pixels for name, im in ec.preprocess(img).items() for c in extract_curves(im, name, 40, 100, 400)
             if c.closed]
    outline = np.array([[10, j] for j in range(20, 40)] + [[12, j] for j in range(39, 19, -1)])
    loops += [outline, outline * 5, outline[:, ::-1], np.array([[3, 4]])]
    got = thin_centrelines(loops, 4.0)
    assert len(got) == len(loops) and any(g is not None for g in got) and any(g is None for g in got)
    for loop, centre in zip(loops, got, strict=True):
        want = thin_centreline(loop, 4.0)
        assert (centre is None) == (want is None)
        assert centre is None or (centre.dtype == want.dtype and np.array_equal(centre, want))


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
    harsh = EdgeCrawler(EdgeCrawlerParams(w_near=5.0, near_free=0.0, min_confidence=0)).detect(img, CAL).fits
    assert max(f.strength for f in harsh) < max(f.strength for f in base)
    zero = EdgeCrawler(EdgeCrawlerParams(w_strength=0, w_length=0, min_confidence=0)).detect(img, CAL).fits
    assert zero and all(f.strength == 0.0 for f in zero)
    # Lines whose 7.3 score is below min_confidence are not published, but counted as removed.
    det = EdgeCrawler(EdgeCrawlerParams(w_near=5.0, near_free=0.0)).detect(img, CAL)
    assert not det.fits and det.counts()["confidence"] >= len(harsh)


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


def _mean_error_near(fits: list[Fit], truth: Fit, tol: float) -> list[float]:
    """Mean |lateral error| over 5-20 m of each fit that stays within `tol` of `truth`."""
    out = []
    for f in fits:
        e = lateral_errors(f, truth)
        if e.size >= 3 and np.abs(e).max() < tol:
            out.append(float(np.abs(e).mean()))
    return out


def test_both_edges_of_a_stripe_become_its_centre_line() -> None:
    """Canny traces a 25 cm stripe's two sides; pairing moves them to where the line is."""
    right, left = Fit(0, 0, 1.8, valid_length=60), Fit(0, 0, -1.8, valid_length=60)
    road = two_lane_road(paint=(Paint(right, width=0.25), Paint(left, width=0.25)))
    img = render(road, GRID)
    for t in (right, left):
        unpaired = _mean_error_near(EdgeCrawler(EdgeCrawlerParams(pair_width=0)).detect(img, CAL).fits, t, 0.4)
        paired = _mean_error_near(EdgeCrawler().detect(img, CAL).fits, t, 0.4)
        assert unpaired and min(unpaired) > 0.08, unpaired  # an edge, half the paint width off
        assert paired and max(paired) < 0.05, paired


def test_a_dark_gap_between_two_stripes_is_not_a_line() -> None:
    """Two 20 cm stripes 30 cm apart: the inner edges face a dark gap, so no line appears in
    it, and each stripe is found at its own centre."""
    a, b = Fit(0, 0, 1.55, valid_length=60), Fit(0, 0, 2.05, valid_length=60)
    img = render(two_lane_road(paint=(Paint(a, width=0.2), Paint(b, width=0.2))), GRID)
    fits = EdgeCrawler().detect(img, CAL).fits
    assert not _mean_error_near(fits, Fit(0, 0, 1.8), 0.1)
    assert _mean_error_near(fits, a, 0.06) and _mean_error_near(fits, b, 0.06)


def test_pairing_helpers() -> None:
    from modules.edge_crawler.pairing import nearest_partner_shift, parallel_pairs, sample_fits

    coeffs = np.array([[0, 0, 1.0], [0, 0, 1.2], [0, 0.005, 1.5], [0, 0, 4.0]])
    s = sample_fits(coeffs, np.array([6.0, 6.0, 6.0, 30.0]), np.array([30.0, 20.0, 30.0, 40.0]), 0.5, 50.0)
    i, j, gap, spread = parallel_pairs(s, 0.04, 0.4, 0.3, 1.0, 10.0)
    pairs = {(int(a), int(b)): float(g) for a, b, g in zip(i, j, gap, strict=True)}
    assert set(pairs) == {(0, 1), (1, 2)}  # 0-2 too far apart, 3 shares no road with them
    assert abs(pairs[(0, 1)] - 0.2) < 1e-9 and spread.min() < 1e-9
    shift = nearest_partner_shift(4, i, j, gap)
    assert np.allclose(shift, [0.1, -0.1, -0.5 * pairs[(1, 2)], 0.0])  # 1's nearest partner is 0


def test_support_lane_width_and_exterior_lines() -> None:
    """Ego lane lines a lane width apart support each other; a sidewalk's edges 2 and 3.5 m
    beyond the right line are exterior, and the one at 3.6 m is no lane line either, because
    the sidewalk's inner edge lies between."""
    from modules.edge_crawler.pairing import sample_fits
    from modules.edge_crawler.support import support

    xs = [-1.8, 1.8, 3.8, 5.4, 0.9]
    coeffs = np.array([[0, 0, x] for x in xs])
    s = sample_fits(coeffs, np.full(5, 6.0), np.array([30.0, 30.0, 30.0, 30.0, 7.0]), 1.0, 50.0)
    credible = np.array([True, True, True, True, True])
    exterior, lane = support(s, credible, 3.6, 2, 0.5, 3.0, 1.0, 0.25)
    assert lane.tolist() == [True, True, False, False, False]  # the short piece shares < 3 m
    assert exterior.tolist() == [False, False, True, True, False]
    # A line that is not credible says nothing about the others: without the inner edge, the
    # outer one, a lane width beyond the right line, passes for a lane line.
    exterior, lane = support(s, np.array([True, True, False, True, True]), 3.6, 2, 0.5, 3.0, 1.0, 0.25)
    assert lane.tolist()[:4] == [True, True, False, True] and not exterior[3]


def test_context_lowers_a_sidewalk_below_the_lane_lines() -> None:
    """A concrete strip beside the road: with the context's lane width, its edges lose the
    lane term and the exterior one (ours, after thesis 11.1); the ego lane's lines keep more.
    Without a context the prior lane width does the same; with no prior, 7.3's score alone."""
    road = two_lane_road(offset=-1.8, extra_edges=(Fit(0, 0, 4.6, valid_length=60),))
    img = render(road, GRID)
    ctx = RoadContext(stamp=0, lane_width=3.6, num_lanes=2)
    with_ctx = EdgeCrawler().detect(img, CAL, ctx).fits
    without = EdgeCrawler(EdgeCrawlerParams(default_lane_width=0)).detect(img, CAL).fits
    prior = EdgeCrawler().detect(img, CAL).fits
    assert [f.strength for f in prior] == [f.strength for f in with_ctx]

    def best(fits: list[Fit], x: float) -> float:
        near = [f.strength for f in fits if abs(float(f.x_at(10.0)) - x) < 0.3]
        return max(near, default=0.0)

    for x in (3.7, 5.5):  # the strip's two long edges
        assert best(without, x) > 0.6 and best(with_ctx, x) <= 0.6
    # The ego lane's lines: the solid right one keeps its score, the dashed centre line (short
    # dashes, a low 7.3 score) still stays above the strip's edges.
    assert best(with_ctx, 1.8) == best(without, 1.8) > 0.9
    assert best(with_ctx, -1.8) > max(best(with_ctx, 3.7), best(with_ctx, 5.5))


def test_in_range_runs_of_many_curves() -> None:
    """The in-range stretches of all curves in one pass: split where a curve leaves the range
    and at every curve's end, each with its curve's index, in order."""
    from modules.edge_crawler.core import in_range_runs

    ok = np.zeros((10, 10), bool)
    ok[:, :5] = True  # columns 0-4 in range
    a = np.array([[i, 0] for i in range(8)])  # 0-4 in, 5-7 out
    b = np.array([[7, 1], [3, 1], [4, 1], [8, 1], [2, 1]])  # out, in, in, out, in
    c = np.array([[1, 2], [2, 2]])  # in, and right after b's last in-range pixel
    runs = in_range_runs([a, b, c], ok)
    assert [(r.tolist(), k) for r, k in runs] == [
        (a[:5].tolist(), 0), (b[1:3].tolist(), 1), (b[4:].tolist(), 1), (c.tolist(), 2)]
    assert in_range_runs([], ok) == [] and in_range_runs([a[5:]], ok) == []
