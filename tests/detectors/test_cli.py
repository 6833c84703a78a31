"""`dexlaunch detect` as a real subprocess: JSON per frame, overlays, and user errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2

from tests.conftest import REPO
from tests.detectors.lidar_logs import scan_stamps, write_lidar_log
from tests.detectors.udacity import IMAGES, LANEGEOM_YAML


def detect(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "detect", *map(str, args)], cwd=REPO,
                          capture_output=True, text=True, timeout=60)


def test_json_per_frame_and_overlays(tmp_path: Path) -> None:
    folder = tmp_path / "frames"
    folder.mkdir()
    for name in ("straight_lines1.jpg", "straight_lines2.jpg"):
        (folder / name).write_bytes((IMAGES / name).read_bytes())
    out = tmp_path / "ov"
    r = detect("rake_edge", folder, "--calibration", LANEGEOM_YAML, "--json", "--overlay", out)
    assert r.returncode == 0, r.stderr
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    assert [row["frame"] for row in rows] == ["straight_lines1", "straight_lines2"]
    for row in rows:
        assert row["detector"] == "rake_edge" and row["fits"]
        cs = [f["c"] for f in row["fits"]]
        assert min(abs(c + 1.8) for c in cs) < 0.3 and min(abs(c - 1.9) for c in cs) < 0.3
        assert {"a", "b", "c", "confidence", "valid_length", "position", "kind"} <= set(row["fits"][0])
    pics = sorted(out.glob("*.png"))
    assert [p.name for p in pics] == ["straight_lines1_rake_edge.png", "straight_lines2_rake_edge.png"]
    assert cv2.imread(str(pics[0])).shape == (720, 1280, 3)


def test_video_input_and_context(tmp_path: Path) -> None:
    video = tmp_path / "clip.avi"
    img = cv2.imread(str(IMAGES / "straight_lines1.jpg"))
    w = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10, (1280, 720))
    for _ in range(3):
        w.write(img)
    w.release()
    ctx = tmp_path / "ctx.yaml"
    ctx.write_text("straight: true\nlane_width: 3.7\npredicted_lines:\n"
                   "  - {a: 0, b: 0, c: -1.8, confidence: 1, valid_length: 40}\n"
                   "  - {a: 0, b: 0, c: 1.9, confidence: 1, valid_length: 40}\n")
    r = detect("edge_crawler", video, "--calibration", LANEGEOM_YAML, "--context", ctx, "--json",
               "--params", '{"downsample": 2}')
    assert r.returncode == 0, r.stderr
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    assert len(rows) == 3
    for row in rows:
        assert row["fits"] and all(f["a"] == 0 for f in row["fits"])  # straight: 1st order
        assert all(min(abs(f["c"] + 1.8), abs(f["c"] - 1.9)) < 1.3 for f in row["fits"])  # expectation


def test_user_errors_exit_2_without_traceback(tmp_path: Path) -> None:
    img = IMAGES / "straight_lines1.jpg"
    cases = [
        (("nope", img, "--calibration", LANEGEOM_YAML), "unknown detector 'nope'"),
        (("rake_edge", img), "--calibration CAL is required"),
        (("rake_edge", tmp_path / "missing.jpg", "--calibration", LANEGEOM_YAML), "no such file"),
        (("rake_edge", img, "--calibration", LANEGEOM_YAML, "--params", '{"rows": "many"}'), "rows"),
        (("rake_edge", img, "--calibration", LANEGEOM_YAML, "--params", "{oops"), "not JSON"),
    ]
    bad_ctx = tmp_path / "bad.yaml"
    bad_ctx.write_text("straight: true\nlane_width: -2\n")
    cases.append((("rake_edge", img, "--calibration", LANEGEOM_YAML, "--context", bad_ctx), f"{bad_ctx}:2"))
    for args, message in cases:
        r = detect(*args)
        assert r.returncode == 2, (args, r.stderr)
        assert message in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_help_explains_the_command() -> None:
    r = subprocess.run([sys.executable, "-m", "dexlaunch", "detect", "--help"], cwd=REPO, capture_output=True,
                       text=True, timeout=30)
    assert r.returncode == 0 and "--overlay OUTDIR" in r.stdout and "lidar_road" in r.stdout


def test_logs_of_camera_frames_and_lidar_scans(tmp_path: Path) -> None:

    from modules.detect_common.synthetic import (
        GroundGrid,
        dexter_camera,
        render,
        road_lidar,
        two_lane_road,
    )
    from modules.lanegeom import save_calibration
    from topics.codec import encode
    from topics.messages import CameraFrame, PixelEncoding

    cam = dexter_camera().calibration("front_center")
    lid = road_lidar()
    save_calibration(cam, tmp_path / "cam.yaml")
    save_calibration(lid, tmp_path / "lidar.yaml")
    img = render(two_lane_road(offset=-1.8), GroundGrid(cam))
    frames: list = []

    def camera(w, k: int, t: int) -> None:  # a frame with every 50th scan
        if not frames:
            frames.append(w.channel("dex/camera/front_center/frame", CameraFrame.SCHEMA))
        if k % 50 == 0:
            frame = CameraFrame(stamp=t, camera_id="front_center", encoding=PixelEncoding.BGR8, width=640,
                                height=480, sequence=k, data=img)
            w.write(frames[0], t, t, encode(frame))

    log = write_lidar_log(tmp_path / "run.mcap", scan_stamps(150), extra=camera)
    r = detect("rake_edge", log, "--calibration", tmp_path / "cam.yaml", "--json")
    assert r.returncode == 0, r.stderr
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    assert len(rows) == 3 and all(min(abs(f["c"] - 1.8) for f in row["fits"]) < 0.2 for row in rows)
    r = detect("lidar_road", log, "--calibration", tmp_path / "lidar.yaml", "--json")
    assert r.returncode == 0, r.stderr
    last = json.loads(r.stdout.splitlines()[-1])
    assert {f["position"] for f in last["fits"] if f["kind"] == "curb"} == {"left_curb", "right_curb"}
    r = detect("lidar_road", log, "--calibration", tmp_path / "cam.yaml")
    assert r.returncode == 2 and "not a lidar calibration" in r.stderr
