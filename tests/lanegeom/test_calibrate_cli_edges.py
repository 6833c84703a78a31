"""`dexlaunch calibrate` edge cases as a real subprocess: bad patterns, outputs, image sizes and
numbers are refused (exit 2, option and value named, no traceback) and no file is written."""

from __future__ import annotations

import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.cli import assert_refused, dexlaunch
from tests.conftest import DATA, REPO

CAL = DATA / "udacity-calibration"
BOARDS = CAL / "camera_cal"
STRAIGHT = CAL / "test_images" / "straight_lines1.jpg"  # 1280x720
SMALL = DATA / "udacity-lanelines" / "test_images" / "solidWhiteRight.jpg"  # 960x540
INTRINSICS = REPO / "modules" / "lanegeom" / "data" / "udacity.yaml"  # 1280x720


def _run(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return dexlaunch("calibrate", *args, timeout=120)


_refused = assert_refused


@pytest.mark.parametrize("pattern", ["2x2", "1x1", "1x9", "9x1"])
def test_chessboard_pattern_sides_above_two(tmp_path: Path, pattern: str) -> None:
    out = tmp_path / "a.yaml"
    _refused(_run("camera", "--chessboard", BOARDS, "--pattern", pattern, "-o", out), "--pattern", repr(pattern))
    assert not out.exists()


def test_outputs_are_checked_before_the_work(tmp_path: Path) -> None:
    _refused(_run("camera", "--chessboard", BOARDS, "-o", tmp_path / "nodir" / "o.yaml"), "-o", "nodir", "does not exist")
    _refused(_run("lidar", "--z", "1", "-o", "/proc/l.yaml"), "-o /proc/l.yaml", "cannot write")
    frame = tmp_path / "frame.png"
    cv2.imwrite(str(frame), np.full((720, 1280, 3), 90, np.uint8))
    _refused(_run("camera", "--calibration", INTRINSICS, "--grid-image", frame, "-o", tmp_path / "g.xyz"), "-o", "g.xyz")
    out = tmp_path / "c.yaml"
    _refused(_run("camera", "--intrinsics", INTRINSICS, "--lane-frame", STRAIGHT, "--grid-image", frame,
                  "--grid-output", "/proc/g.png", "-o", out), "--grid-output /proc/g.png")
    assert not out.exists()


def test_lane_frames_must_match_the_intrinsics_size(tmp_path: Path) -> None:
    out = tmp_path / "u.yaml"
    r = _run("camera", "--intrinsics", INTRINSICS, "--lane-frame", SMALL, "-o", out)
    _refused(r, f"--lane-frame {SMALL}", "960x540", "1280x720", str(INTRINSICS))
    r = _run("camera", "--intrinsics", INTRINSICS, "--lane-frame", STRAIGHT, "--lane-frame", SMALL, "-o", out)
    _refused(r, "960x540", "1280x720")
    assert not out.exists()
    # The matching frame still calibrates.
    r = _run("camera", "--intrinsics", INTRINSICS, "--lane-frame", STRAIGHT,
             "--lane-frame", CAL / "test_images" / "straight_lines2.jpg", "-o", out)
    assert r.returncode == 0, r.stderr
    assert out.is_file()


@pytest.mark.parametrize("args, option, value", [
    (["camera", "--intrinsics", str(INTRINSICS), "--lane-frame", str(STRAIGHT), "--lane-width", "nan"], "--lane-width", "nan"),
    (["camera", "--intrinsics", str(INTRINSICS), "--lane-frame", str(STRAIGHT), "--lane-width", "-3"], "--lane-width", "-3"),
    (["camera", "--intrinsics", str(INTRINSICS), "--lane-frame", str(STRAIGHT), "--lane-width", "1e9"], "--lane-width", "1e9"),
    (["camera", "--points", "p.csv", "--size", "640x480", "--ransac-threshold", "-1"], "--ransac-threshold", "-1"),
    (["camera", "--points", "p.csv", "--size", "640x480", "--ransac-threshold", "inf"], "--ransac-threshold", "inf"),
    (["lidar", "--z", "nan"], "--z", "nan"),
    (["lidar", "--z", "1", "--meet-ground", "nan"], "--meet-ground", "nan"),
    (["lidar", "--z", "1", "--meet-ground", "-7"], "--meet-ground", "-7"),
    (["lidar", "--pitch", "1e999"], "--pitch", "1e999"),
    (["lidar", "--pitch", "200"], "--pitch", "200"),
    (["lidar", "--yaw=-inf"], "--yaw", "-inf"),  # = : argparse takes a bare -inf for an option
])
def test_numbers_must_be_finite_and_in_range(tmp_path: Path, args: list[str], option: str, value: str) -> None:
    out = tmp_path / "c.yaml"
    _refused(_run(*args, "-o", out), f"argument {option}", repr(value))
    assert not out.exists()


def test_size_message_says_wxh(tmp_path: Path) -> None:
    pairs = tmp_path / "p.csv"
    pairs.write_text("i,j,x,y\n1,2,3,4\n")
    _refused(_run("camera", "--points", pairs, "--size", "abc", "-o", tmp_path / "c.yaml"),
             "--size must look like WxH such as 640x480, got 'abc'")
