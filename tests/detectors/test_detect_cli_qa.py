"""`dexlaunch detect` on the damaged and hostile inputs QA found: records of a log that do not
decode, camera ids that are not file names, repeated frame names, an unreadable image in a
folder and a cut-off video. Each goes on with the good data, says what it left out, no traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

from modules.detect_common.synthetic import dexter_camera
from tests.conftest import REPO
from tests.detectors.lidar_logs import scan_stamps, write_lidar_log
from tests.detectors.udacity import IMAGES, LANEGEOM_YAML

CAMERA_TOPIC = "dex/camera/front_center/frame"


def detect(*args: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "detect", *map(str, args)], cwd=REPO,
                          capture_output=True, text=True, timeout=120)


def no_traceback(r: subprocess.CompletedProcess[str], code: int) -> None:
    assert r.returncode == code, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr


def frames_of(r: subprocess.CompletedProcess[str]) -> list[str]:
    return [json.loads(line)["frame"] for line in r.stdout.splitlines()]


def _camera_log(path: Path, records: list[bytes | tuple[str, int]]) -> None:
    """A log of `CAMERA_TOPIC`: each record is raw bytes, or (camera_id, sequence) of a real frame."""
    from logs.mcapfile import McapLogWriter
    from modules.detect_common.synthetic import GroundGrid, render, two_lane_road
    from topics.codec import encode
    from topics.messages import CameraFrame, PixelEncoding

    img = render(two_lane_road(offset=-1.8), GroundGrid(dexter_camera().calibration("front_center")))
    w = McapLogWriter(str(path), chunk_bytes=64 * 1024)
    ch = w.channel(CAMERA_TOPIC, CameraFrame.SCHEMA)
    for k, rec in enumerate(records):
        t = 1_000_000_000 + k * 66_666_666
        if isinstance(rec, tuple):
            rec = encode(CameraFrame(stamp=t, camera_id=rec[0], encoding=PixelEncoding.BGR8, width=640,
                                     height=480, sequence=rec[1], data=img))
        w.write(ch, t, t, rec)
    w.close()


# 1. records that do not decode -----------------------------------------------------------------


def test_camera_records_that_do_not_decode_are_dropped_counted_and_exit_1(tmp_path: Path,
                                                                            front_cal_file: Path) -> None:
    from topics.codec import encode
    from topics.messages import LineReport

    log = tmp_path / "cam.mcap"
    _camera_log(log, [("front_center", 0), b"\x93garbage", ("front_center", 2),
                      encode(LineReport(stamp=1, fits=[]))])
    r = detect("rake_edge", log, "--calibration", front_cal_file, "--json")
    no_traceback(r, 1)
    assert frames_of(r) == ["front_center_000000", "front_center_000002"]
    lines = [line for line in r.stderr.splitlines() if "dropped" in line]
    assert lines == [f"dexlaunch detect: {log}: dropped 2 records that did not decode: {CAMERA_TOPIC} 2 "
                     "(first: not msgpack: ExtraData: unpack(b) received extra data.)"], r.stderr


def _state_at(k: int) -> bytes:
    from topics.codec import encode
    from topics.messages import PhysicalState

    t = scan_stamps(k + 1)[-1]
    return encode(PhysicalState(stamp=t, latitude=41.5, longitude=-81.6, heading=0, speed=8.0))


def test_lidar_and_state_records_that_do_not_decode_are_dropped_per_topic(tmp_path: Path,
                                                                          lidar_cal_file: Path) -> None:
    # States 1 and 4 are not msgpack; scan 3 is a state (another schema on the scan topic).
    log = write_lidar_log(tmp_path / "lidar.mcap", scan_stamps(6),
                          state_bytes=lambda k, b: b"\xc1" if k in (1, 4) else b,
                          scan_bytes=lambda k, b: _state_at(k) if k == 3 else b)
    r = detect("lidar_road", log, "--calibration", lidar_cal_file, "--json")
    no_traceback(r, 1)
    assert frames_of(r) == [f"road_{k:06d}" for k in (0, 1, 2, 4, 5)]
    lines = [line for line in r.stderr.splitlines() if "dropped" in line]
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"dexlaunch detect: {log}: dropped 3 records that did not decode: "), lines
    assert ("dex/lidar/road/scan 1 (first: schema 'dex.PhysicalState' is not the expected 'dex.LidarScan')"
            in lines[0]), lines
    assert "dex/vehicle/state 2 (first: not msgpack: " in lines[0], lines


# 2. and 3. overlay names -----------------------------------------------------------------------


def test_camera_ids_that_are_not_file_names_stay_inside_the_overlay_folder(tmp_path: Path,
                                                                          front_cal_file: Path) -> None:
    log = tmp_path / "ids.mcap"
    _camera_log(log, [("../../escaped", 0), ("a/b", 1), ("ünï code", 2), ("-ok.x", 3)])
    out = tmp_path / "o1" / "o2" / "ov"
    r = detect("rake_edge", log, "--calibration", front_cal_file, "--json", "--overlay", out)
    no_traceback(r, 0)
    names = ["_.._.._escaped_000000", "a_b_000001", "_n__code_000002", "-ok.x_000003"]
    assert frames_of(r) == names
    assert sorted(p.name for p in out.iterdir()) == sorted(f"{n}_rake_edge.png" for n in names)
    assert [p for p in tmp_path.rglob("*.png") if p.parent != out] == []


def test_log_frames_with_equal_names_get_distinct_names_and_overlays(tmp_path: Path,
                                                                    front_cal_file: Path) -> None:
    log = tmp_path / "dup.mcap"
    _camera_log(log, [("front_center", 0), ("front_center", 0), ("front_center", 1), ("front_center", 0)])
    out = tmp_path / "ov"
    r = detect("rake_edge", log, "--calibration", front_cal_file, "--json", "--overlay", out)
    no_traceback(r, 0)
    names = ["front_center_000000", "front_center_000000-2", "front_center_000001", "front_center_000000-3"]
    assert frames_of(r) == names
    assert sorted(p.name for p in out.iterdir()) == sorted(f"{n}_rake_edge.png" for n in names)


# 4. an unreadable image in a folder ------------------------------------------------------------


def test_a_folder_goes_on_after_an_unreadable_image_and_counts_them(tmp_path: Path) -> None:
    folder = tmp_path / "frames"
    folder.mkdir()
    frame = (IMAGES / "straight_lines1.jpg").read_bytes()
    (folder / "a.jpg").write_bytes(frame)
    (folder / "b.png").write_bytes(b"")
    (folder / "c.jpg").write_bytes(frame)
    (folder / "d.jpg").write_bytes(frame[:3000])
    r = detect("rake_edge", folder, "--calibration", LANEGEOM_YAML, "--json")
    # bad input: exit 2, as for one unreadable image (docs/conventions.md), but only at the end
    no_traceback(r, 2)
    assert frames_of(r) == ["a", "c"]
    err = r.stderr.splitlines()
    assert f"dexlaunch detect: {folder / 'b.png'}: not a readable image" in err, r.stderr
    assert any(line.startswith(f"dexlaunch detect: {folder / 'd.jpg'}: not a readable image") for line in err)
    assert err[-1] == f"dexlaunch detect: {folder}: 2 of 4 files could not be read", r.stderr


# 5. a cut-off video ----------------------------------------------------------------------------


def test_a_truncated_video_says_how_far_it_got_and_exits_1(tmp_path: Path) -> None:
    img = cv2.resize(cv2.imread(str(IMAGES / "straight_lines1.jpg")), (1280, 720))
    video = tmp_path / "clip.avi"
    w = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10, (1280, 720))
    for _ in range(6):
        w.write(img)
    w.release()
    whole = detect("rake_edge", video, "--calibration", LANEGEOM_YAML)
    no_traceback(whole, 0)
    assert len(whole.stdout.splitlines()) == 6 and "video ended" not in whole.stderr, whole.stderr

    cut = tmp_path / "cut.avi"
    data = video.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    r = detect("rake_edge", cut, "--calibration", LANEGEOM_YAML)
    no_traceback(r, 1)
    k = len(r.stdout.splitlines())
    assert 0 < k < 6, r.stdout
    assert (f"dexlaunch detect: {cut}: video ended after {k} of 6 frames (truncated or damaged?)"
            in r.stderr.splitlines()), r.stderr


def test_a_lidar_stamp_that_jumps_starts_the_memory_again_as_the_live_node_does(
        tmp_path: Path, lidar_cal_file: Path) -> None:
    # Before, the command dead-reckoned over any gap (and kept old points unmoved when a stamp
    # went back) where the live node clears its memory: a log and the live run differed.
    from modules.lidar_road.core import scan_step

    assert scan_step(None, 5, (8.0, 0.0)) == (None, False)
    assert scan_step(10, 5, (8.0, 0.0)) == (None, True)  # back in time
    assert scan_step(0, 2_000_000_000, (8.0, 0.0)) == (None, True)  # a 2 s gap
    motion, restart = scan_step(0, 13_333_333, (8.0, 0.0))
    assert not restart and motion is not None and abs(motion.dy - 8.0 / 75) < 1e-3

    # The last scan comes 1.5 s after the one before (a gap): over it, the command moved the
    # memory by dead-reckoning (12 m at 8 m/s) and fitted it with the new scan.
    stamps = scan_stamps(29) + [2_900_000_000]
    jumped = detect("lidar_road", write_lidar_log(tmp_path / "jump.mcap", stamps), "--calibration",
                    lidar_cal_file, "--json")
    # The same last scan alone: write the whole drive, keep only its last record pair.
    alone_log = write_lidar_log(tmp_path / "alone.mcap", stamps,
                                state_bytes=lambda k, b: b if k == 29 else b"\xc1",
                                scan_bytes=lambda k, b: b if k == 29 else b"\xc1")
    alone = detect("lidar_road", alone_log, "--calibration", lidar_cal_file, "--json")
    no_traceback(jumped, 0)
    no_traceback(alone, 1)  # 29 records of each topic dropped
    last = json.loads(jumped.stdout.splitlines()[-1])["fits"]
    fresh = json.loads(alone.stdout.splitlines()[-1])["fits"]
    assert last == fresh  # after the gap, only that scan: the memory started again


def test_a_frame_of_another_shape_than_the_calibration_is_left_out(tmp_path: Path) -> None:
    # Before, a 3x3000 noise image gave two "lines" against a 1280x720 calibration. A frame of
    # the same aspect (a half-size image) is mapped by scale and detected.
    tall = tmp_path / "tall.png"
    cv2.imwrite(str(tall), np.random.default_rng(0).integers(0, 256, (3000, 3, 3), np.uint8))
    r = detect("color_roadbed", tall, "--calibration", LANEGEOM_YAML)
    no_traceback(r, 2)
    assert "1 frame left out, not of the calibration's shape" in r.stderr and "3x3000" in r.stderr
    assert r.stdout == ""
    half = tmp_path / "half.png"
    cv2.imwrite(str(half), cv2.imread(str(IMAGES / "test1.jpg"))[::2, ::2])
    r = detect("rake_edge", half, "--calibration", LANEGEOM_YAML)
    no_traceback(r, 0)
    assert r.stdout.startswith("half: ") and " 0 lines" not in r.stdout
