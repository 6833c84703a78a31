"""The real Udacity camera: chessboard intrinsics and the lane-frame ground calibration.

Reads ../shared/data/udacity-calibration in place and the committed
modules/lanegeom/data/udacity.yaml.
"""

import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from modules.lanegeom.calibrate_camera import calibrate_chessboards
from modules.lanegeom.calibrate_lanes import find_lane_lines
from modules.lanegeom.calibration_io import load_calibration
from tests.conftest import DATA, REPO

CAL_DIR = DATA / "udacity-calibration"
UDACITY_YAML = REPO / "modules" / "lanegeom" / "data" / "udacity.yaml"
FRAMES = [CAL_DIR / "test_images" / f"straight_lines{n}.jpg" for n in (1, 2)]


@pytest.fixture(scope="module")
def chessboards():
    if not CAL_DIR.is_dir():
        pytest.fail(f"shared data not found at {CAL_DIR}")
    photos = sorted((CAL_DIR / "camera_cal").glob("*.jpg"))
    assert len(photos) == 20
    return calibrate_chessboards([(p.name, cv2.imread(str(p))) for p in photos], (9, 6))


def test_chessboards_found_rms_and_barrel_distortion(chessboards):
    assert len(chessboards.found) >= 17
    assert chessboards.rms_px <= 1.1
    assert chessboards.distortion[0] < 0  # k1: barrel distortion
    assert chessboards.size == (1280, 720)


def _paint_on_ground(cal, frame, side):
    """Ground points of the raw paint pixels within 4 px of one detected lane line."""
    raw = cv2.imread(str(frame))
    und = cv2.undistort(raw, cal.camera_matrix, cal.distortion)
    m, q = getattr(find_lane_lines(und), side)
    hls = cv2.cvtColor(raw, cv2.COLOR_BGR2HLS)
    jj, ii = np.nonzero((hls[..., 1] > 200) | ((hls[..., 2] > 100) & (hls[..., 0] > 12) & (hls[..., 0] < 35)))
    raw_pts = np.column_stack([ii, jj]).astype(float)
    near = np.abs(cal.undistort_pixels(raw_pts)[:, 0] - (m * cal.undistort_pixels(raw_pts)[:, 1] + q)) < 4
    xy = cal.image_to_ground(raw_pts[near])  # raw pixels: the lens model is part of the mapping
    return xy[(xy[:, 1] > 7) & (xy[:, 1] < 30)]


@pytest.mark.parametrize("frame", FRAMES, ids=lambda p: p.stem)
def test_lane_lines_are_straight_parallel_and_3_7_m_apart(shared_data, frame):
    cal = load_calibration(UDACITY_YAML)
    fits = {}
    for side in ("left", "right"):
        xy = _paint_on_ground(cal, frame, side)
        assert len(xy) > 100  # a dashed line has about 150 paint pixels in this range
        coeffs = np.polyfit(xy[:, 1], xy[:, 0], 2)
        fits[side] = coeffs
        residual = xy[:, 0] - np.polyval(coeffs, xy[:, 1])
        assert np.sqrt(np.mean(residual**2)) < 0.1  # paint is about 0.15 m wide
        y = np.linspace(7, 30, 24)
        assert np.ptp(np.polyval(coeffs, y)) < 0.15  # straight ahead: x barely changes over 23 m
    width = np.polyval(fits["right"], [8.0, 20.0, 30.0]) - np.polyval(fits["left"], [8.0, 20.0, 30.0])
    assert np.all(np.abs(width - 3.7) < 0.15)


def test_cli_regenerates_the_committed_calibration(shared_data, tmp_path):
    out = tmp_path / "udacity.yaml"
    cmd = [sys.executable, "-m", "dexlaunch", "calibrate", "camera", "--chessboard", str(CAL_DIR / "camera_cal"),
           "--lane-frame", str(FRAMES[0]), "--lane-frame", str(FRAMES[1]), "--id", "udacity", "-o", str(out),
           "--grid-image", str(FRAMES[0])]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert report["chessboard"]["found"] >= 17 and 1.0 < report["residuals"]["camera_height_m"] < 1.5
    new, committed = load_calibration(out), load_calibration(UDACITY_YAML)
    assert np.allclose(new.ground_from_image, committed.ground_from_image, rtol=1e-6, atol=1e-12)
    grid = cv2.imread(str(out.with_suffix(".grid.png")))
    assert grid is not None and grid.shape == (720, 1280, 3)
