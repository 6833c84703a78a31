"""`file:` and `images:` cameras: real decoding, real pacing, sidecar timing."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from hal.camera import CameraError, CameraNotFound, EndOfStream, SpecError, open_camera
from hal.camera.files.playback import CloseSignal
from hal.camera.files.timestamps import StampRow
from tests.camera.recordings import value_of, write_avi, write_pngs
from tests.conftest import DATA

MS = 1_000_000
VIDEO = DATA / "udacity-lanelines" / "test_videos" / "solidWhiteRight.mp4"


def test_real_video_plays_at_15_fps() -> None:
    assert VIDEO.is_file(), f"missing shared data {VIDEO}"
    cam = open_camera(f"file:{VIDEO}?fps=15")
    try:
        assert (cam.info.width, cam.info.height, cam.info.fps) == (960, 540, 15.0)
        t = []
        frames = []
        for _ in range(24):
            frames.append(cam.read())
            t.append(time.monotonic())
    finally:
        cam.close()
    rate = (len(t) - 1) / (t[-1] - t[0])
    assert 14.0 < rate < 16.0, rate
    assert [f.sequence for f in frames] == list(range(24))
    # Stamps sit on the absolute schedule: 1/15 s apart to within a millisecond.
    steps = [b.stamp_ns - a.stamp_ns for a, b in zip(frames, frames[1:], strict=False)]
    assert all(abs(s - 1e9 / 15) < 1 * MS for s in steps), steps
    assert frames[0].data.shape == (540, 960, 3)


def test_sidecar_replays_real_timing_and_numbers(tmp_path: Path) -> None:
    offsets = [0, 100, 150, 400, 450, 500]
    rows = [StampRow(s, 5_000 * MS + o * MS) for s, o in zip([0, 1, 2, 5, 6, 7], offsets, strict=True)]
    path = write_avi(tmp_path / "drive.avi", 6, rows=rows)
    cam = open_camera(f"file:{path}")
    arrivals, frames = [], []
    try:
        for _ in range(6):
            frames.append(cam.read())
            arrivals.append(time.monotonic_ns())
    finally:
        cam.close()
    assert [f.sequence for f in frames] == [0, 1, 2, 5, 6, 7]
    assert [value_of(f.data) for f in frames] == list(range(6))
    got = [(a - arrivals[0]) / MS for a in arrivals]
    assert all(abs(g - o) < 40 for g, o in zip(got, offsets, strict=True)), got
    stamps = [(f.stamp_ns - frames[0].stamp_ns) / MS for f in frames]
    assert all(abs(s - o) < 1 for s, o in zip(stamps, offsets, strict=True)), stamps


def test_recorded_stamps_and_loop_numbers(tmp_path: Path) -> None:
    rows = [StampRow(10 + i, 7_000 * MS + i * 50 * MS) for i in range(3)]
    path = write_avi(tmp_path / "loop.avi", 3, rows=rows)
    cam = open_camera(f"file:{path}?stamps=recorded&loop=1&pace=0")
    try:
        frames = [cam.read() for _ in range(7)]
    finally:
        cam.close()
    assert [f.sequence for f in frames] == [10, 11, 12, 13, 14, 15, 16]
    assert [f.stamp_ns for f in frames[:4]] == [r.stamp_ns for r in rows] + [7_150 * MS]
    assert [value_of(f.data) for f in frames] == [0, 1, 2, 0, 1, 2, 0]


def test_end_of_stream_without_loop(tmp_path: Path) -> None:
    path = write_avi(tmp_path / "short.avi", 2)
    cam = open_camera(f"file:{path}?pace=0")
    try:
        cam.read()
        cam.read()
        with pytest.raises(EndOfStream, match="2 frames"):
            cam.read()
    finally:
        cam.close()


def test_file_errors(tmp_path: Path) -> None:
    with pytest.raises(CameraNotFound, match="no such file"):
        open_camera(f"file:{tmp_path}/none.avi")
    junk = tmp_path / "junk.avi"
    junk.write_bytes(b"not a video at all" * 10)
    with pytest.raises(CameraError, match="cannot decode"):
        open_camera(f"file:{junk}")
    with pytest.raises(SpecError, match="no path"):
        open_camera("file:?fps=15")
    good = write_avi(tmp_path / "g.avi", 3, rows=[StampRow(0, 1), StampRow(1, 2)])
    with pytest.raises(CameraError, match="2 rows"):
        open_camera(f"file:{good}")


def test_image_folder_with_sidecar(tmp_path: Path) -> None:
    rows = [StampRow(i * 2, 1_000 * MS + i * 40 * MS) for i in range(4)]
    folder = write_pngs(tmp_path / "run", 4, rows=rows)
    cam = open_camera(f"images:{folder}/*.png?stamps=recorded")
    try:
        assert (cam.info.width, cam.info.height) == (64, 48)
        frames = [cam.read() for _ in range(4)]
        with pytest.raises(EndOfStream):
            cam.read()
    finally:
        cam.close()
    assert [value_of(f.data) for f in frames] == [0, 1, 2, 3]
    assert [f.sequence for f in frames] == [0, 2, 4, 6]
    assert [f.stamp_ns for f in frames] == [r.stamp_ns for r in rows]


def test_image_folder_errors(tmp_path: Path) -> None:
    with pytest.raises(CameraNotFound, match="no image files"):
        open_camera(f"images:{tmp_path}/*.png?fps=10")
    folder = write_pngs(tmp_path / "f", 2)
    with pytest.raises(SpecError, match="fps"):
        open_camera(f"images:{folder}")  # a plain folder works, but needs a rate
    cam = open_camera(f"images:{folder}?fps=10&pace=0")
    cam.read()
    (folder / "frame_0001.png").unlink()
    with pytest.raises(CameraError, match="disappeared"):
        cam.read()
    cam.close()


def test_close_ends_a_long_wait_at_once(tmp_path: Path) -> None:
    # A sidecar with a 30 s gap: the second read waits for it until close() from another thread.
    rows = [StampRow(0, 1_000 * MS), StampRow(1, 31_000 * MS)]
    cam = open_camera(f"file:{write_avi(tmp_path / 'gap.avi', 2, rows=rows)}")
    cam.read()
    closer = threading.Timer(0.2, cam.close)
    t = time.monotonic()
    closer.start()
    try:
        with pytest.raises(EndOfStream, match="closed"):
            cam.read()
    finally:
        closer.cancel()
        cam.close()
    assert time.monotonic() - t < 10.0  # woken by close(), far before the 30 s slot


def test_close_signal() -> None:
    sig = CloseSignal()
    assert sig.wait(0.01) is False and sig.wait(0) is False
    sig.set()
    sig.set()  # twice is fine
    assert sig.wait(5.0) is True and sig.wait(0) is True  # stays set
