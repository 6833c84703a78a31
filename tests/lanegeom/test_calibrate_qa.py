"""QA defects of `dexlaunch calibrate`, as a real subprocess on the real Udacity chessboard photos:
a wrong pattern, photos of another size, huge or non-finite point pairs, unbounded sizes and
mounts, non-UTF-8 point files, option conflicts found late, progress, implausible lane frames."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from modules.lanegeom.calibrate_camera import homography_from_pairs
from tests.cli import assert_refused, dexlaunch
from tests.conftest import DATA

BOARDS = DATA / "udacity-calibration" / "camera_cal"
FOUR = ["calibration2.jpg", "calibration3.jpg", "calibration10.jpg", "calibration13.jpg"]  # 9x6 boards, 1280x720
PAIRS = "i,j,x,y\n{first},400,-2,5\n540,400,2,5\n200,300,-2,10\n440,300,2,10\n"


def _run(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return dexlaunch("calibrate", *args, timeout=120)


def _boards(tmp_path: Path, names: list[str] = FOUR) -> Path:
    folder = tmp_path / "boards"
    folder.mkdir()
    for name in names:
        shutil.copy(BOARDS / name, folder / name)
    return folder


def test_wrong_pattern_is_refused_by_its_rms(tmp_path: Path) -> None:
    out = tmp_path / "x.yaml"
    r = _run("camera", "--chessboard", _boards(tmp_path), "--pattern", "3x3", "-o", out)
    assert_refused(r, "3x3", "RMS", code=1)
    assert not out.exists()


def test_right_pattern_still_calibrates(tmp_path: Path) -> None:
    out = tmp_path / "x.yaml"
    r = _run("camera", "--chessboard", _boards(tmp_path), "-o", out)
    assert r.returncode == 0, r.stderr
    assert out.exists()


def test_photo_of_another_size_is_left_out_and_named(tmp_path: Path) -> None:
    folder = _boards(tmp_path)
    small = cv2.resize(cv2.imread(str(BOARDS / "calibration12.jpg")), (640, 360))
    cv2.imwrite(str(folder / "small.png"), small)
    out = tmp_path / "x.yaml"
    r = _run("camera", "--chessboard", folder, "-o", out)
    assert r.returncode == 0, r.stderr
    assert "small.png" in r.stderr and "640x360" in r.stderr, r.stderr
    assert '"found": 4' in r.stdout, r.stdout


def test_too_few_photos_of_the_common_size_is_refused(tmp_path: Path) -> None:
    folder = _boards(tmp_path, FOUR[:2])
    for n, name in enumerate(["calibration12.jpg", "calibration14.jpg"]):
        cv2.imwrite(str(folder / f"small{n}.png"), cv2.resize(cv2.imread(str(BOARDS / name)), (640, 360)))
    out = tmp_path / "x.yaml"
    assert_refused(_run("camera", "--chessboard", folder, "-o", out), "small0.png", code=1)
    assert not out.exists()


def test_huge_pixel_value_is_refused_with_file_and_line(tmp_path: Path) -> None:
    pairs = tmp_path / "pbig.csv"
    pairs.write_text(PAIRS.format(first="1e308"))
    out = tmp_path / "x.yaml"
    assert_refused(_run("camera", "--points", pairs, "--size", "640x480", "-o", out), f"{pairs}:2", "1e+308")
    assert not out.exists()


def test_ground_point_beyond_a_kilometre_is_refused(tmp_path: Path) -> None:
    pairs = tmp_path / "far.csv"
    pairs.write_text(PAIRS.format(first="100").replace("-2,5", "-2,5000", 1))
    out = tmp_path / "x.yaml"
    assert_refused(_run("camera", "--points", pairs, "--size", "640x480", "-o", out), f"{pairs}:2", "5000")
    assert not out.exists()


def test_non_finite_homography_is_refused() -> None:
    ij = np.array([[1e308, 400], [540, 400], [200, 300], [440, 300]], float)
    xy = np.array([[-2, 5], [2, 5], [-2, 10], [2, 10]], float)
    with pytest.raises(ValueError, match="finite"):
        homography_from_pairs(ij, xy, (640, 480))


def test_size_beyond_the_loader_limit_is_refused(tmp_path: Path) -> None:
    pairs = tmp_path / "p.csv"
    pairs.write_text(PAIRS.format(first="100"))
    out = tmp_path / "x.yaml"
    assert_refused(_run("camera", "--points", pairs, "--size", "999999x480", "-o", out), "--size", "100000")
    assert not out.exists()


def test_point_file_not_utf8_is_refused(tmp_path: Path) -> None:
    pairs = tmp_path / "p.csv"
    pairs.write_bytes(b"i,j,x,y\n100,400,-2,5\n540,400,2,5\n200,300,\xff2,10\n440,300,2,10\n")
    assert_refused(_run("camera", "--points", pairs, "--size", "640x480", "-o", tmp_path / "x.yaml"),
                   f"{pairs}:4: not UTF-8 text")


def test_point_file_with_bom_is_read(tmp_path: Path) -> None:
    pairs = tmp_path / "p.csv"
    pairs.write_bytes(b"\xef\xbb\xbf" + PAIRS.format(first="100").encode())
    r = _run("camera", "--points", pairs, "--size", "640x480", "-o", tmp_path / "x.yaml")
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize(("extra", "needle"), [
    (["--grid-image", "frame.jpg"], "--grid-image"),
    (["--size", "640x480"], "--size"),
])
def test_option_conflicts_before_any_photo(tmp_path: Path, extra: list[str], needle: str) -> None:
    # The folder does not exist: a check made after the photos would complain about it instead.
    r = _run("camera", "--chessboard", tmp_path / "none", *extra, "-o", tmp_path / "x.yaml")
    assert_refused(r, needle)
    assert "not a folder" not in r.stderr


def test_lidar_pitch_with_meet_ground_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "l.yaml"
    assert_refused(_run("lidar", "--z", "1", "--meet-ground", "7", "--pitch", "10", "-o", out), "--pitch", "--meet-ground")
    assert not out.exists()


@pytest.mark.parametrize("axis", ["--x", "--y", "--z"])
def test_lidar_translation_is_bounded(tmp_path: Path, axis: str) -> None:
    out = tmp_path / "l.yaml"
    assert_refused(_run("lidar", f"{axis}=1e308", "-o", out), axis)
    assert not out.exists()


def test_chessboard_progress_per_photo(tmp_path: Path) -> None:
    r = _run("camera", "--chessboard", _boards(tmp_path), "-o", tmp_path / "x.yaml")
    assert r.returncode == 0, r.stderr
    assert "calibration10.jpg: board found (1/4)" in r.stderr, r.stderr
    assert "calibration3.jpg: board found (4/4)" in r.stderr, r.stderr


def test_lane_frame_without_lanes_is_refused(tmp_path: Path) -> None:
    intrinsics = Path(__file__).resolve().parents[2] / "modules" / "lanegeom" / "data" / "udacity.yaml"
    out = tmp_path / "x.yaml"
    r = _run("camera", "--intrinsics", intrinsics, "--lane-frame", BOARDS / "calibration2.jpg", "-o", out)
    assert_refused(r, "calibration2.jpg", "lane", code=1)
    assert not out.exists()


def test_lane_lines_giving_an_implausible_camera_height_are_refused() -> None:
    from modules.lanegeom.calibrate_lanes import find_lane_lines, lane_geometry
    from modules.lanegeom.calibration_io import load_calibration

    cal = load_calibration(Path(__file__).resolve().parents[2] / "modules" / "lanegeom" / "data" / "udacity.yaml")
    frame = cv2.imread(str(DATA / "udacity-calibration" / "test_images" / "straight_lines1.jpg"))
    lines = find_lane_lines(cv2.undistort(frame, cal.camera_matrix, cal.distortion))
    assert 1.0 < lane_geometry(lines, cal.camera_matrix, 3.7).height < 1.5
    with pytest.raises(ValueError, match="above the road"):
        lane_geometry(lines, cal.camera_matrix, 0.1)  # a 10 cm "lane": the camera 3 cm up


def test_a_few_boards_among_many_photos_are_not_enough(tmp_path: Path) -> None:
    # A wrong --pattern matches a corner of the real board in a few photos, and those few can
    # reproject well (7x5 on the 9x6 set: 3 of 20 at 1.2 px, k1 -0.96 against the true -0.27).
    # Here: 3 boards among 8 photos of the same size, 5 of them road frames without a board.
    folder = _boards(tmp_path, FOUR[:3])
    roads = DATA / "udacity-calibration" / "test_images"
    for k, road in enumerate(sorted(roads.glob("*.jpg"))[:5]):
        shutil.copy(road, folder / f"road{k}.jpg")
    out = tmp_path / "x.yaml"
    r = _run("camera", "--chessboard", folder, "-o", out)
    assert_refused(r, "found in only 3 of 8 images; need 4", "--pattern", code=1)
    assert not out.exists()
