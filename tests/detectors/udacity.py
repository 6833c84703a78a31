"""The Udacity camera's calibration for the real-image tests.

lanegeom owns modules/lanegeom/data/udacity.yaml (chessboards + straight-road frames). Until it
exists, a stand-in homography from the lane lines of straight_lines1.jpg is used: the four
points on the two lines that are commonly used with this camera, taken as a 3.7 m lane between
6 m and 30 m ahead, with no lens distortion. Say which one was used in the test output.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from modules.lanegeom import CameraCalibration, load_calibration
from tests.conftest import DATA

REPO = Path(__file__).resolve().parents[2]
LANEGEOM_YAML = REPO / "modules" / "lanegeom" / "data" / "udacity.yaml"
IMAGES = DATA / "udacity-calibration" / "test_images"
STRAIGHT = ("straight_lines1.jpg", "straight_lines2.jpg")
HALF_LANE = 1.85  # m

# Hand-labelled ego-lane lines on the straight frames (1280x720 px): (i, j) near and far.
EGO_LINES_PX = {
    "straight_lines1.jpg": {"left": ((205, 720), (580, 460)), "right": ((1110, 720), (703, 460))},
    "straight_lines2.jpg": {"left": ((220, 720), (583, 460)), "right": ((1110, 720), (705, 460))},
}


def stand_in() -> CameraCalibration:
    px = np.array([[205, 720], [580, 460], [1110, 720], [703, 460]], dtype=np.float32)
    ground = np.array([[-HALF_LANE, 6.0], [-HALF_LANE, 30.0], [HALF_LANE, 6.0], [HALF_LANE, 30.0]], dtype=np.float32)
    h = cv2.getPerspectiveTransform(px, ground)
    return CameraCalibration(calibration_id="udacity-standin", size=(1280, 720), ground_from_image=h)


def udacity_calibration() -> CameraCalibration:
    if LANEGEOM_YAML.exists():
        cal = load_calibration(LANEGEOM_YAML)
        assert isinstance(cal, CameraCalibration)
        return cal
    return stand_in()


def ego_truth(name: str, cal: CameraCalibration) -> list:
    """The labelled ego-lane lines of a straight frame as ground fits (left, right)."""
    out = []
    for side in ("left", "right"):
        out.append(cal.fit_from_image(np.array(EGO_LINES_PX[name][side], dtype=float), order=1))
    return out
