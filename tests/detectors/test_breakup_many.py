"""The batched curve breakup (7.2.2) gives the recursive one's segments, in its order."""

from __future__ import annotations

import numpy as np

from modules.detect_common.synthetic import GroundGrid, dexter_camera, render, two_lane_road
from modules.edge_crawler import EdgeCrawler
from modules.edge_crawler.breakup import break_up, break_up_many, fit_mse
from modules.edge_crawler.curves import extract_curves


def _rendered_curves() -> list[np.ndarray]:
    cal = dexter_camera().calibration("front_center")
    img = render(two_lane_road(), GroundGrid(cal), 3)
    ec = EdgeCrawler()
    return [c.pixels for name, im in ec.preprocess(img).items() for c in extract_curves(im, name, 40, 100, 400)]


def test_same_segments_as_the_recursive_breakup() -> None:
    rng = np.random.default_rng(4)
    zigzag = np.column_stack([np.arange(60), np.abs((np.arange(60) % 20) - 10)])  # splits at each corner
    wobble = np.column_stack([np.arange(50), np.round(3 * np.sin(np.arange(50) / 4) + rng.normal(0, 0.3, 50))])
    runs = [zigzag, wobble, zigzag[:5], *_rendered_curves()]
    kept, dropped = break_up_many(runs, 0.5, 1.5, 8)
    n_dropped = 0
    for run, segs in zip(runs, kept, strict=True):
        ref_kept, ref_dropped = break_up(run, 0.5, 1.5, 8)
        n_dropped += len(ref_dropped)
        assert len(segs) == len(ref_kept)
        assert all(np.array_equal(a, b) for a, b in zip(segs, ref_kept, strict=True))
    assert len(dropped) == n_dropped
    assert len(kept[0]) >= 3 and kept[2] == []


def test_batched_fit_mse_matches_the_single_one() -> None:
    from modules.edge_crawler.breakup import _fit_mse_many

    curves = [c for c in _rendered_curves() if len(c) >= 8][:30]
    lens = np.array([len(c) for c in curves])
    got = _fit_mse_many(np.concatenate(curves).astype(float), np.repeat(np.arange(len(curves)), lens),
                        np.r_[0, np.cumsum(lens)[:-1]], lens)
    want = np.array([fit_mse(c) for c in curves])
    assert np.allclose(got, want, rtol=1e-6, atol=1e-9)
