"""The Udacity camera's calibration for the real-image tests.

lanegeom owns modules/lanegeom/data/udacity.yaml (chessboards + straight-road frames); the
ego-lane lines of the straight frames are labelled here by hand, in pixels, as the truth.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from modules.lanegeom import CameraCalibration, load_calibration
from tests.conftest import DATA

REPO = Path(__file__).resolve().parents[2]
LANEGEOM_YAML = REPO / "modules" / "lanegeom" / "data" / "udacity.yaml"
IMAGES = DATA / "udacity-calibration" / "test_images"
STRAIGHT = ("straight_lines1.jpg", "straight_lines2.jpg")

# Hand-labelled ego-lane lines on the straight frames (1280x720 px): (i, j) near and far.
EGO_LINES_PX = {
    "straight_lines1.jpg": {"left": ((205, 720), (580, 460)), "right": ((1110, 720), (703, 460))},
    "straight_lines2.jpg": {"left": ((220, 720), (583, 460)), "right": ((1110, 720), (705, 460))},
}


def udacity_calibration() -> CameraCalibration:
    cal = load_calibration(LANEGEOM_YAML)
    assert isinstance(cal, CameraCalibration), LANEGEOM_YAML
    return cal


def ego_truth(name: str, cal: CameraCalibration) -> list:
    """The labelled ego-lane lines of a straight frame as ground fits (left, right)."""
    out = []
    for side in ("left", "right"):
        out.append(cal.fit_from_image(np.array(EGO_LINES_PX[name][side], dtype=float), order=1))
    return out
