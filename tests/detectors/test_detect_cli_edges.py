"""`dexlaunch detect` on bad inputs, outputs and contexts: one clear line naming the file (and line)
and the value, exit 2 for bad input and 1 for a damaged log, never a traceback."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

from modules.detect_common.synthetic import dexter_camera
from modules.lanegeom import save_calibration
from modules.rake_edge import RakeEdge, RakeEdgeParams
from tests.conftest import DATA, REPO
from tests.detectors.lidar_logs import scan_stamps, write_lidar_log
from tests.detectors.udacity import IMAGES, LANEGEOM_YAML

FRAME = IMAGES / "straight_lines1.jpg"
LANELINES = DATA / "udacity-lanelines" / "test_images"


def detect(*args: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "detect", *map(str, args)], cwd=REPO,
                          capture_output=True, text=True, timeout=120)


def refused(r: subprocess.CompletedProcess[str], message: str, code: int = 2) -> None:
    """Exit `code`, `message` in one line of stderr, no traceback."""
    assert r.returncode == code, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    assert any(message in line for line in r.stderr.splitlines()), r.stderr


# --overlay -----------------------------------------------------------------------------------


def test_overlay_folder_that_cannot_be_made_is_refused_before_any_frame(tmp_path: Path) -> None:
    a_file = tmp_path / "taken"
    a_file.write_text("not a folder")
    for out, message in [(Path("/proc/nope"), "--overlay /proc/nope: cannot make the folder"),
                         (a_file, f"--overlay {a_file}: exists and is not a folder"),
                         (a_file / "sub", f"--overlay {a_file / 'sub'}: cannot make the folder")]:
        r = detect("edge_crawler", FRAME, "--calibration", LANEGEOM_YAML, "--overlay", out)
        refused(r, message)
        assert r.stdout == ""  # checked before processing, not after the first frame


def test_same_stem_images_get_distinct_names_and_overlays(tmp_path: Path) -> None:
    folder = tmp_path / "frames"
    folder.mkdir()
    img = cv2.imread(str(FRAME))
    cv2.imwrite(str(folder / "a.png"), img)
    cv2.imwrite(str(folder / "a.jpg"), img)
    cv2.imwrite(str(folder / "b.png"), img)
    out = tmp_path / "ov"
    r = detect("rake_edge", folder, "--calibration", LANEGEOM_YAML, "--json", "--overlay", out)
    assert r.returncode == 0, r.stderr
    assert [json.loads(line)["frame"] for line in r.stdout.splitlines()] == ["a.jpg", "a.png", "b"]
    assert sorted(p.name for p in out.iterdir()) == ["a.jpg_rake_edge.png", "a.png_rake_edge.png",
                                                     "b_rake_edge.png"]


# images --------------------------------------------------------------------------------------


def test_rake_edge_core_on_tiny_images_finds_no_lines() -> None:
    cal = dexter_camera().calibration("front_center")
    assert RakeEdge().detect(np.zeros((1, 1, 3), np.uint8), cal).fits == []
    assert RakeEdge(RakeEdgeParams(downsample=8)).detect(np.full((7, 5, 3), 90, np.uint8), cal).fits == []


def test_tiny_image_gives_zero_lines_on_the_command_line(tmp_path: Path) -> None:
    # 16x9 px: the calibration's aspect (1280x720), scaled down as far as it goes. (A 1x1
    # image is of another shape, and left out: tests/detectors/test_detect_cli_qa.py.)
    tiny = tmp_path / "tiny.png"
    cv2.imwrite(str(tiny), np.zeros((9, 16, 3), np.uint8))
    r = detect("rake_edge", tiny, "--calibration", LANEGEOM_YAML)
    assert r.returncode == 0 and "tiny: 0 lines" in r.stdout, r.stderr


def test_truncated_jpeg_is_refused_like_a_truncated_png(tmp_path: Path) -> None:
    cut = tmp_path / "t.jpg"
    cut.write_bytes((LANELINES / "solidWhiteCurve.jpg").read_bytes()[:5000])
    refused(detect("rake_edge", cut, "--calibration", LANEGEOM_YAML), f"{cut}: not a readable image")
    folder = tmp_path / "frames"
    folder.mkdir()
    (folder / "a.jpg").write_bytes(FRAME.read_bytes())
    (folder / "b.jpg").write_bytes(cut.read_bytes())
    refused(detect("rake_edge", folder, "--calibration", LANEGEOM_YAML), f"{folder / 'b.jpg'}: not a readable image")
    png = tmp_path / "t.png"
    ok, buf = cv2.imencode(".png", cv2.imread(str(FRAME)))
    png.write_bytes(buf.tobytes()[:5000])
    refused(detect("rake_edge", png, "--calibration", LANEGEOM_YAML), f"{png}: not a readable image")


def test_negative_limit_is_refused() -> None:
    refused(detect("rake_edge", FRAME, "--calibration", LANEGEOM_YAML, "--limit", "-1"),
            "argument --limit: '-1' must be >= 0")


# calibration ---------------------------------------------------------------------------------


def test_intrinsics_only_calibration_is_refused_with_the_way_to_finish_it(tmp_path: Path) -> None:
    cal = dataclasses.replace(dexter_camera().calibration("i"), ground_from_image=None)
    path = tmp_path / "i.yaml"
    save_calibration(cal, path)
    assert "ground_from_image" not in path.read_text()
    r = detect("rake_edge", FRAME, "--calibration", path)
    refused(r, f"{path}: has no ground_from_image (intrinsics only); add a lane frame with "
               "dexlaunch calibrate camera --intrinsics")
    assert r.stdout == ""


def test_bad_calibration_files_name_file_and_line(tmp_path: Path) -> None:
    empty = tmp_path / "c.yaml"
    empty.write_text("calibration_id: c\nkind: camera\nimage_size: [1280, 720]\ncamera_matrix:\n"
                     "ground_from_image: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n")
    refused(detect("rake_edge", FRAME, "--calibration", empty), f"{empty}:4: camera_matrix: expected numbers, got nothing")
    dup = tmp_path / "d.yaml"
    dup.write_text(LANEGEOM_YAML.read_text() + "calibration_id: other\n")
    line = len(dup.read_text().splitlines())
    refused(detect("rake_edge", FRAME, "--calibration", dup), f"{dup}:{line}: duplicate key 'calibration_id'")
    binary = tmp_path / "b.yaml"
    binary.write_bytes(b"\xff\xfe bad")
    refused(detect("rake_edge", FRAME, "--calibration", binary), f"{binary}: not UTF-8 text")


# --context -----------------------------------------------------------------------------------

LINE = "{a: 0, b: 0, c: -1.8, confidence: 1, valid_length: 40}"


def test_context_numbers_must_be_finite_and_huge_lengths_draw(tmp_path: Path) -> None:
    huge = tmp_path / "huge.yaml"
    huge.write_text("predicted_lines:\n  - {a: 0, b: 0, c: -1.8, confidence: 1, valid_length: 1e308}\n")
    out = tmp_path / "ov"
    r = detect("edge_crawler", FRAME, "--calibration", LANEGEOM_YAML, "--context", huge, "--overlay", out)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert [p.name for p in out.iterdir()] == ["straight_lines1_edge_crawler.png"]
    nan = tmp_path / "nan.yaml"
    nan.write_text(f"predicted_lines:\n  - {LINE}\n  - a: .nan\n    b: 0\n    c: 1.9\n    confidence: 1\n"
                   "    valid_length: 40\n")
    refused(detect("rake_edge", FRAME, "--calibration", LANEGEOM_YAML, "--context", nan),
            f"{nan}:3: predicted_lines.1.a: Input should be a finite number (got nan)")
    inf = tmp_path / "inf.yaml"
    inf.write_text("straight: true\npredicted_lines:\n  - {a: 0, b: 0, c: 1, confidence: 1, valid_length: 1e999}\n")
    refused(detect("rake_edge", FRAME, "--calibration", LANEGEOM_YAML, "--context", inf),
            f"{inf}:3: predicted_lines.0.valid_length: Input should be a finite number (got '1e999')")


def test_context_errors_name_the_line_of_the_value_and_unknown_fields(tmp_path: Path) -> None:
    cases = {
        f"predicted_lines:\n  - {LINE}\n  - {{a: 0, b: 0, c: x, confidence: 1, valid_length: 40}}\n":
            ":3: predicted_lines.1.c: Input should be a valid number",
        "straight: true\nlane_wdith: 3.5\n": ":2: lane_wdith: unknown field",
        f"predicted_lines:\n  - {LINE}\n  - {{a: 0, b: 0, c: 1, confidence: 1, valid_length: 40, colour: red}}\n":
            ":3: predicted_lines.1.colour: unknown field",
        "straight: true\n  bad: [\n": ":2: not valid YAML: mapping values are not allowed here",
        "lane_width: 3.5\nlane_width: 3.7\n": ":2: duplicate key 'lane_width'; first given at line 1",
    }
    for k, (text, message) in enumerate(cases.items()):
        ctx = tmp_path / f"ctx{k}.yaml"
        ctx.write_text(text)
        refused(detect("rake_edge", FRAME, "--calibration", LANEGEOM_YAML, "--context", ctx), f"{ctx}{message}")
    binary = tmp_path / "b.yaml"
    binary.write_bytes(b"\xff\xfe bad")
    refused(detect("rake_edge", FRAME, "--calibration", LANEGEOM_YAML, "--context", binary), f"{binary}: not UTF-8 text")


# damaged logs --------------------------------------------------------------------------------


def _lidar_log(path: Path, scans: int = 40) -> None:
    write_lidar_log(path, scan_stamps(scans))


def test_damaged_logs_are_read_up_to_the_damage_then_exit_1(tmp_path: Path, lidar_cal_file: Path) -> None:
    from logs.reader import LogReader

    log = tmp_path / "run.mcap"
    _lidar_log(log)
    r = detect("lidar_road", log, "--calibration", lidar_cal_file)
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 40 and r.stderr == "", r.stderr

    cut = tmp_path / "cut.mcap"
    data = log.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    r = detect("lidar_road", cut, "--calibration", lidar_cal_file)
    refused(r, f"{cut}: damaged log, read up to the damage: ", code=1)
    assert " at byte " in r.stderr and 0 < len(r.stdout.splitlines()) < 40

    with LogReader(str(log)) as reader:
        first = min(c.offset for c in reader.contents.chunks)
    bad = bytearray(data)
    for k in range(first + 40, first + 60):  # inside the first chunk's compressed records
        bad[k] ^= 0x5A
    corrupt = tmp_path / "corrupt.mcap"
    corrupt.write_bytes(bytes(bad))
    r = detect("lidar_road", corrupt, "--calibration", lidar_cal_file)
    refused(r, f"{corrupt}: damaged log, read up to the damage: damaged chunk at byte {first}", code=1)
    assert "no frames found" not in r.stderr


def test_a_truncated_log_of_camera_frames_warns_and_exits_1(tmp_path: Path, front_cal_file: Path) -> None:
    from logs.mcapfile import McapLogWriter
    from modules.detect_common.synthetic import GroundGrid, render, two_lane_road
    from topics.codec import encode
    from topics.messages import CameraFrame, PixelEncoding

    cam = dexter_camera().calibration("front_center")
    img = render(two_lane_road(offset=-1.8), GroundGrid(cam))
    log = tmp_path / "cam.mcap"
    w = McapLogWriter(str(log), chunk_bytes=64 * 1024)
    ch = w.channel("dex/camera/front_center/frame", CameraFrame.SCHEMA)
    for k in range(4):
        t = 1_000_000_000 + k * 66_666_666
        w.write(ch, t, t, encode(CameraFrame(stamp=t, camera_id="front_center", encoding=PixelEncoding.BGR8,
                                             width=640, height=480, sequence=k, data=img)))
    w.close()
    cut = tmp_path / "cut.mcap"
    data = log.read_bytes()
    cut.write_bytes(data[: len(data) * 5 // 8])
    r = detect("rake_edge", cut, "--calibration", front_cal_file)
    refused(r, f"{cut}: damaged log, read up to the damage: ", code=1)
    assert " at byte " in r.stderr and 0 < len(r.stdout.splitlines()) < 4, r.stdout
