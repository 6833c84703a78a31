"""Real images: the Edge Crawler and the Rake Edge find the ego lane's two lines on both
straight frames of the Udacity camera (issue 9 acceptance)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from modules.detect_common.evaluate import found_lines, lateral_errors
from modules.detect_common.overlay import draw_overlay
from modules.edge_crawler import EdgeCrawler, EdgeCrawlerParams
from modules.lanegeom import CameraCalibration
from modules.rake_edge import RakeEdge
from tests.detectors.udacity import IMAGES, STRAIGHT, ego_truth, udacity_calibration

# The Udacity frames are 1280x720 with a wide lens: at /4 (320x180) the far dashes of
# straight_lines1 are 3-8 px long, under the minimum curve length, so the Edge Crawler runs at
# /2 (640x360) here, about DEXTER's pixels across a lane at 640x480.
EC_PARAMS = EdgeCrawlerParams(downsample=2, min_length_px=12)


@pytest.fixture(scope="module")
def cal() -> CameraCalibration:
    return udacity_calibration()


@pytest.mark.parametrize("name", STRAIGHT)
@pytest.mark.parametrize("detector", ["edge_crawler", "rake_edge"])
def test_finds_both_ego_lines(name: str, detector: str, cal, tmp_path) -> None:
    img = cv2.imread(str(IMAGES / name))
    assert img is not None, IMAGES / name
    core = EdgeCrawler(EC_PARAMS) if detector == "edge_crawler" else RakeEdge()
    det = core.detect(img, cal)
    truth = ego_truth(name, cal)
    assert found_lines(det.fits, truth) == [True, True], [(f.c, f.b, f.strength) for f in det.fits]
    # The best fit on each line is within 20 cm of it over 5-20 m.
    for t in truth:
        errs = [np.abs(lateral_errors(f, t)).max() for f in det.fits if lateral_errors(f, t).size >= 3]
        assert min(errs) <= 0.2
    out = tmp_path / f"{detector}_{name}.png"
    cv2.imwrite(str(out), draw_overlay(img, cal, det, title=detector))
    assert cv2.imread(str(out)).shape == img.shape


def test_rake_edge_lines_are_confident(cal) -> None:
    """The rake's fit on each ego line carries at least moderate confidence on a clean frame."""
    img = cv2.imread(str(IMAGES / "straight_lines2.jpg"))
    det = RakeEdge().detect(img, cal)
    truth = ego_truth("straight_lines2.jpg", cal)
    for t in truth:
        near = [f for f in det.fits if lateral_errors(f, t).size and np.abs(lateral_errors(f, t)).max() < 0.3]
        assert near and max(f.strength for f in near) >= 0.4


def test_edge_crawler_rejects_sky_and_hills(cal) -> None:
    """Every kept fit starts on the road ahead, and the filters did remove curves."""
    img = cv2.imread(str(IMAGES / "straight_lines1.jpg"))
    det = EdgeCrawler(EC_PARAMS).detect(img, cal)
    counts = det.counts()
    assert counts.get("range", 0) > 0 and counts.get("breakup", 0) > 0
    assert all(0 <= f.start <= f.valid_length <= EC_PARAMS.far for f in det.fits)
