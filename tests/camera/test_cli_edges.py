"""`dexlaunch camera grab` on hostile input: read timeouts honoured, bad sidecars, truncated
JPEGs and non-finite numbers refused with the file and value, never a traceback or a hang."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from hal.camera import open_camera
from hal.camera.errors import FrameNotDue
from tests.conftest import DATA, REPO

VIDEO = DATA / "udacity-lanelines" / "test_videos" / "solidWhiteRight.mp4"


def grab(*args: str, timeout: float = 30) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "camera", "grab", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def pngs(folder: Path, n: int = 2) -> Path:
    folder.mkdir()
    for i in range(n):
        cv2.imwrite(str(folder / f"{i:03d}.png"), np.full((8, 8, 3), 40 * i, np.uint8))
    return folder


def test_grab_honours_timeout_on_a_slow_recording(tmp_path: Path) -> None:
    t0 = time.monotonic()
    r = grab(f"file:{VIDEO}?fps=0.01", "-o", str(tmp_path / "g.png"), "--skip", "1",
             "--timeout", "1", timeout=20)
    assert r.returncode == 1, r.stderr
    assert "no frame within 1 s" in r.stderr and "Traceback" not in r.stderr
    assert time.monotonic() - t0 < 15  # the frame was due in 100 s


def test_read_timeout_keeps_the_frame_for_the_next_read(tmp_path: Path) -> None:
    folder = pngs(tmp_path / "imgs", 3)
    cam = open_camera(f"images:{folder}?fps=4")
    try:
        assert cam.read(1.0).sequence == 0
        with pytest.raises(FrameNotDue):
            cam.read(0.01)  # frame 1 is due 0.25 s after frame 0
        assert cam.read(1.0).sequence == 1  # not skipped, not reloaded out of order
        assert cam.read(1.0).sequence == 2
    finally:
        cam.close()


def test_huge_recorded_interval_is_refused_with_file_and_line(tmp_path: Path) -> None:
    folder = pngs(tmp_path / "imgs")
    (folder / "timestamps.csv").write_text("sequence,stamp_ns\n0,100\n"
                                           "1,100000000000000000000000000\n")
    r = grab(f"images:{folder}?stamps=recorded", "-o", str(tmp_path / "g.png"))
    assert r.returncode == 2, r.stderr
    assert f"{folder / 'timestamps.csv'}:3:" in r.stderr
    assert "100000000000000000000000000" in r.stderr and "Traceback" not in r.stderr


def test_non_monotonic_stamps_are_refused(tmp_path: Path) -> None:
    folder = pngs(tmp_path / "imgs")
    (folder / "timestamps.csv").write_text("sequence,stamp_ns\n0,200\n1,100\n")
    r = grab(f"images:{folder}?stamps=recorded", "-o", str(tmp_path / "g.png"))
    assert r.returncode == 2 and f"{folder / 'timestamps.csv'}:3:" in r.stderr, r.stderr


def test_non_utf8_sidecar_is_named(tmp_path: Path) -> None:
    folder = pngs(tmp_path / "imgs")
    (folder / "timestamps.csv").write_bytes(b"sequence,stamp_ns\n0,100\n1,\xff200\n")
    r = grab(f"images:{folder}", "-o", str(tmp_path / "g.png"))
    assert r.returncode == 2, r.stderr
    assert f"{folder / 'timestamps.csv'}:3: not UTF-8 text" in r.stderr
    assert "Traceback" not in r.stderr


def test_truncated_jpeg_is_refused(tmp_path: Path) -> None:
    folder = tmp_path / "jpgs"
    folder.mkdir()
    ok, buf = cv2.imencode(".jpg", np.random.default_rng(0).integers(0, 255, (64, 64, 3),
                                                                      dtype=np.uint8))
    assert ok
    (folder / "a.jpg").write_bytes(buf.tobytes()[: len(buf) // 2])
    r = grab(f"images:{folder}?fps=1", "-o", str(tmp_path / "g.png"))
    assert r.returncode == 1, r.stderr
    assert str(folder / "a.jpg") in r.stderr and "truncated JPEG" in r.stderr
    assert not (tmp_path / "g.png").exists()
    (folder / "a.jpg").write_bytes(buf.tobytes())  # the whole file is fine
    r = grab(f"images:{folder}?fps=1", "-o", str(tmp_path / "g.png"))
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("fps", ["inf", "1e400", "nan", "1e-300"])
def test_non_finite_or_absurd_fps_is_refused(tmp_path: Path, fps: str) -> None:
    folder = pngs(tmp_path / "imgs")
    r = grab(f"images:{folder}?fps={fps}", "-o", str(tmp_path / "g.png"))
    assert r.returncode == 2 and f"fps='{fps}'" in r.stderr, r.stderr


@pytest.mark.parametrize("fps", ["inf", "1e400", "nan"])
def test_device_fps_must_be_finite(fps: str) -> None:
    from hal.camera import SpecError
    from hal.camera.spec import parse_spec, positive_float

    with pytest.raises(SpecError, match="positive number"):
        parse_spec(f"v4l2:/dev/video0?fps={fps}").take({"fps": positive_float()})


@pytest.mark.parametrize("t", ["nan", "inf", "-1", "0"])
def test_grab_timeout_must_be_finite_and_positive(tmp_path: Path, t: str) -> None:
    folder = pngs(tmp_path / "imgs")
    r = grab(f"images:{folder}?fps=1", "-o", str(tmp_path / "g.png"), "--timeout", t)
    assert r.returncode == 2 and "--timeout" in r.stderr, r.stderr
