"""Defects QA found in the camera layer: a 1-pixel-wide image for YUV 4:2:2, bad frames at the
end of a recording, `images:DIR/*` and the sidecar, sidecar row counts, `grab -o` checked
before the grab. Real files, a real CameraPump, real node and dexlaunch processes."""

from __future__ import annotations

import re
import subprocess
import sys
import threading
from pathlib import Path

import cv2
import numpy as np
import pytest

from hal.camera import SpecError, open_camera
from hal.camera.files.timestamps import StampRow, TimestampFileError, parse_timestamps
from hal.camera.pump import CameraPump
from hal.camera.spec import parse_spec, positive_float, positive_int
from tests.camera.recordings import write_avi, write_pngs
from tests.camera.test_node import start_node, stop
from tests.conftest import REPO, start_thread, wait_until
from topics.messages import CameraFrame, ModuleStatus

MS = 1_000_000


def grab(*args: str, timeout: float = 30) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "camera", "grab", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def rows(n: int) -> list[StampRow]:
    return [StampRow(i, 1_000 * MS + i * 50 * MS) for i in range(n)]


# ---- 1. a 1-pixel-wide frame cannot be cropped to an even width -------------------------------
def test_one_pixel_wide_image_is_skipped_as_bad_and_the_node_lives(hub, tmp_path: Path) -> None:
    bus, ep = hub
    folder = tmp_path / "odd"
    folder.mkdir()
    cv2.imwrite(str(folder / "000.png"), np.full((1, 1, 3), 90, np.uint8))
    status = bus.latest("dex/status/camera_q", timeout=5.0, model=ModuleStatus)
    proc = start_node(ep, {"spec": f"images:{folder}?fps=10", "camera_id": "q", "encoding": "yuyv"},
                      name="camera_q")
    try:
        assert wait_until(lambda: (st := status.get()) is not None and st.message.startswith("finished"),
                          20), status.get()
        msg = status.get().message
        assert "bad 1 " in msg and "published 0" in msg and "1x1 frame" in msg, msg
        assert proc.poll() is None
        assert stop(proc) == 0
    finally:
        stop(proc)
    assert "Traceback" not in proc.stdout.read()


def test_one_pixel_wide_frame_among_good_ones_is_skipped(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "f", 3)
    cv2.imwrite(str(folder / "frame_0001.png"), np.full((5, 1, 3), 90, np.uint8))
    out: list[CameraFrame] = []
    pump = CameraPump(f"images:{folder}?fps=50&pace=0", "c", out.append, encoding="uyvy")
    pump.run(threading.Event())
    assert pump.stats.finished and [m.sequence for m in out] == [0, 2]
    assert pump.stats.bad == 1 and pump.stats.dropped == 0


# ---- 2. bad frames at the end of a recording ------------------------------------------------
def test_bad_frames_at_the_end_of_a_recording_are_counted(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "f", 5)
    (folder / "frame_0003.png").write_text("not an image\n")
    (folder / "frame_0004.png").write_bytes(b"")
    out: list[CameraFrame] = []
    pump = CameraPump(f"images:{folder}?fps=50&pace=0", "c", out.append, encoding="bgr8")
    pump.run(threading.Event())
    assert pump.stats.finished and len(out) == 3
    assert pump.stats.bad == 2 and "bad 2 " in pump.stats.summary()
    assert "frame_0004.png" in pump.stats.last_bad


# ---- 3. images:DIR/* and the sidecar ---------------------------------------------------------
def test_glob_keeps_only_image_files_beside_a_sidecar(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "f", 3, rows=rows(3))
    cam = open_camera(f"images:{folder}/*?pace=0&stamps=recorded")
    try:
        frames = [cam.read() for _ in range(3)]
    finally:
        cam.close()
    assert [f.stamp_ns for f in frames] == [r.stamp_ns for r in rows(3)]


def test_sidecar_row_count_mismatch_is_a_sidecar_error(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "f", 3, rows=rows(2))
    with pytest.raises(TimestampFileError, match=r"timestamps\.csv has 2 rows for 3 images"):
        open_camera(f"images:{folder}")
    video = write_avi(tmp_path / "v.avi", 4, rows=rows(3))
    with pytest.raises(TimestampFileError, match=r"v\.avi\.timestamps\.csv has 3 rows"):
        open_camera(f"file:{video}")
    r = grab(f"images:{folder}", "-o", str(tmp_path / "x.png"))
    assert r.returncode == 2 and "timestamps.csv has 2 rows" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


# ---- 4. grab -o checked before the grab ------------------------------------------------------
@pytest.mark.parametrize(("name", "reason"), [
    ("missing/frame.png", "does not exist"),
    ("adir.png", "is a folder"),
    ("frame.xyz", "cannot write a .xyz image"),
    ("frame", "suffix-less"),
])
def test_grab_checks_the_output_before_grabbing(tmp_path: Path, name: str, reason: str) -> None:
    (tmp_path / "adir.png").mkdir()
    folder = write_pngs(tmp_path / "f", 2)
    r = grab(f"images:{folder}?fps=10", "-o", str(tmp_path / name))
    assert r.returncode == 2 and reason in r.stderr and "-o" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_grab_writes_the_frame(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "f", 2)
    out = tmp_path / "frame.png"
    r = grab(f"images:{folder}?fps=10", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert cv2.imread(str(out)).shape == (48, 64, 3)
    assert re.search(r'"sequence": 0', r.stdout)


# ---- 6. only plain ASCII numbers -------------------------------------------------------------
@pytest.mark.parametrize("fps", ["1_5", "15+", "%2B15", "%2015", "١٥", "1_0.5"])  # as in a URL
def test_spec_numbers_must_be_plain_ascii(tmp_path: Path, fps: str) -> None:
    folder = write_pngs(tmp_path / "f", 2)
    with pytest.raises(SpecError, match="fps="):
        open_camera(f"images:{folder}?fps={fps}")
    with pytest.raises(SpecError, match="width="):
        parse_spec(f"v4l2:/dev/null?width={fps}").take({"width": positive_int()})


def test_plain_spec_numbers_still_parse(tmp_path: Path) -> None:
    spec = parse_spec("v4l2:/dev/null?width=640&fps=15.5&x=1e2")
    assert spec.take({"width": positive_int(), "fps": positive_float(), "x": positive_float()}) == \
        {"width": 640, "fps": 15.5, "x": 100.0}


@pytest.mark.parametrize("cell", ["1_000", "+1", "١"])
def test_sidecar_numbers_must_be_plain_ascii(cell: str) -> None:
    with pytest.raises(TimestampFileError, match=r"t\.csv:3: .* is not two integers"):
        parse_timestamps(f"sequence,stamp_ns\n0,100\n{cell},200\n", "t.csv")
    with pytest.raises(TimestampFileError, match=r"t\.csv:3: .* is not two integers"):
        parse_timestamps(f"sequence,stamp_ns\n0,100\n5,{cell}00\n", "t.csv")


# ---- 6. a loop must not take numbers past int64 ----------------------------------------------
def test_a_loop_ends_before_its_numbers_pass_int64(tmp_path: Path) -> None:
    top = 2**63 - 1
    folder = write_pngs(tmp_path / "f", 2, rows=[StampRow(top - 3, top - 300), StampRow(top - 2, top - 200)])
    out: list[CameraFrame] = []
    pump = CameraPump(f"images:{folder}?loop=1&pace=0&stamps=recorded", "c", out.append)
    th, stop_ev = start_thread(pump.run)
    th.join(timeout=10)
    stop_ev.set()
    assert not th.is_alive() and pump.stats.finished, pump.stats.summary()
    assert [m.sequence for m in out] == [top - 3, top - 2, top - 1, top]  # the next is past int64
    assert "int64" in pump.stats.last_error
