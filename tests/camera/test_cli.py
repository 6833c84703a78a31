"""`dexlaunch camera list` and `dexlaunch camera grab`, run as real processes."""

from __future__ import annotations

import glob
import json
import subprocess
import sys
from pathlib import Path

import cv2

from tests.conftest import DATA, REPO

VIDEO = DATA / "udacity-lanelines" / "test_videos" / "solidWhiteRight.mp4"


def dexlaunch(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "camera", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=60)


def test_list_says_clearly_when_there_is_no_camera() -> None:
    r = dexlaunch("list")
    assert r.returncode == 0, r.stderr
    assert "V4L2 cameras:" in r.stdout and "IIDC cameras:" in r.stdout
    if not glob.glob("/dev/video*"):
        assert "none found (/dev/video* matched no capture device)" in r.stdout
    assert "none found (libdc1394 sees no camera" in r.stdout
    j = json.loads(dexlaunch("list", "--json").stdout)
    assert j["iidc"] == [] and j["iidc_note"] == ""
    assert len(j["v4l2"]) + len(j["v4l2_skipped"]) == len(glob.glob("/dev/video*"))


def test_grab_writes_one_frame(tmp_path: Path) -> None:
    out = tmp_path / "frame.png"
    r = dexlaunch("grab", f"file:{VIDEO}?pace=0", "-o", str(out), "--skip", "2")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["sequence"] == 2 and (info["width"], info["height"]) == (960, 540)
    img = cv2.imread(str(out))
    assert img is not None and img.shape == (540, 960, 3)


def test_grab_errors_without_tracebacks(tmp_path: Path) -> None:
    bad = dexlaunch("grab", "file:x.avi?fps=zero", "-o", str(tmp_path / "a.png"))
    assert bad.returncode == 2 and "fps='zero'" in bad.stderr and "Traceback" not in bad.stderr
    gone = dexlaunch("grab", f"v4l2:{tmp_path}/video9", "-o", str(tmp_path / "a.png"))
    assert gone.returncode == 1 and "no such device" in gone.stderr and "Traceback" not in gone.stderr
    nosuffix = dexlaunch("grab", f"file:{VIDEO}", "-o", str(tmp_path / "frame"))
    assert nosuffix.returncode == 2 and "suffix" in nosuffix.stderr


def test_help_explains_specs() -> None:
    r = dexlaunch("grab", "--help")
    assert r.returncode == 0 and "v4l2:/dev/video0" in r.stdout and "iidc:" in r.stdout
