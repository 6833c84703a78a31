"""`dexlaunch calibrate` as a real subprocess: outputs, residuals and user errors."""

import json
import subprocess
import sys

import numpy as np

from modules.lanegeom.calibration_io import load_calibration
from modules.lanegeom.camera import Intrinsics, PinholeCamera
from modules.lanegeom.rotation import Mount
from tests.conftest import REPO


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "calibrate", *args],
                          capture_output=True, text=True, timeout=60, cwd=REPO)


def _pairs_csv(path, n=25, noise=0.3):
    cam = PinholeCamera(Intrinsics.from_lens(6.0, (3.6, 2.7), (640, 480)), Mount(y=2.0, z=1.9, pitch=-7.0), (640, 480))
    rng = np.random.default_rng(0)
    xy = np.column_stack([rng.uniform(-4, 4, n), rng.uniform(6, 30, n)])
    ij = cam.calibration().ground_to_image(xy) + rng.normal(0, noise, (n, 2))
    lines = ["i,j,x,y", "# hand-marked cones"] + [f"{a:.2f},{b:.2f},{c:.3f},{d:.3f}" for (a, b), (c, d) in zip(ij, xy, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return cam


def test_points_to_yaml_with_residuals_and_grid(tmp_path):
    cam = _pairs_csv(tmp_path / "pairs.csv")
    image = tmp_path / "frame.png"
    import cv2

    cv2.imwrite(str(image), np.full((480, 640, 3), 90, np.uint8))
    out = tmp_path / "front.yaml"
    proc = _run("camera", "--points", str(tmp_path / "pairs.csv"), "--size", "640x480", "-o", str(out), "--grid-image", str(image))
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert report["residuals"]["rms_px"] < 1.0 and report["residuals"]["inliers"] == 25
    cal = load_calibration(out)
    assert cal.calibration_id == "front"
    probe = np.array([[0.0, 12.0], [2.0, 25.0]])
    assert np.abs(cal.image_to_ground(cam.calibration().ground_to_image(probe)) - probe).max() < 0.15
    grid = cv2.imread(str(out.with_suffix(".grid.png")))
    assert (grid != 90).any()  # grid points were drawn
    # Grid only, from the saved file.
    proc = _run("camera", "--calibration", str(out), "--grid-image", str(image), "-o", str(tmp_path / "g.png"))
    assert proc.returncode == 0, proc.stderr
    assert cv2.imread(str(tmp_path / "g.png")).shape == (480, 640, 3)


def test_bad_input_names_file_line_and_value_without_traceback(tmp_path):
    bad = tmp_path / "pairs.csv"
    bad.write_text("i,j,x,y\n1,2,3,4\n5,6,seven,8\n")
    proc = _run("camera", "--points", str(bad), "--size", "640x480", "-o", str(tmp_path / "c.yaml"))
    assert proc.returncode == 2 and f"{bad}:3: not a number: 'seven'" in proc.stderr
    assert "Traceback" not in proc.stderr
    proc = _run("camera", "--chessboard", str(tmp_path / "missing"), "-o", str(tmp_path / "c.yaml"))
    assert proc.returncode == 2 and "missing: not a folder" in proc.stderr
    proc = _run("camera", "--points", str(bad), "--size", "640by480", "-o", str(tmp_path / "c.yaml"))
    assert proc.returncode == 2 and "--size must look like" in proc.stderr
    (tmp_path / "broken.yaml").write_text("calibration_id: x\nkind: camera\nimage_size: [1, 2, 3]\n")
    proc = _run("camera", "--calibration", str(tmp_path / "broken.yaml"), "--grid-image", "x.png", "-o", str(tmp_path / "g.png"))
    assert proc.returncode == 2 and "broken.yaml:3: image_size: expected shape [2]" in proc.stderr


def test_lidar_meets_ground_and_help(tmp_path):
    out = tmp_path / "lidar.yaml"
    proc = _run("lidar", "--y", "2.0", "--z", "1.0", "--meet-ground", "7", "--id", "road", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    assert abs(json.loads(proc.stdout)["centre_beam_meets_ground_at_y_m"] - 9.0) < 1e-9
    assert load_calibration(out).mount.pitch < 0
    helps = [_run(*args, "--help") for args in ((), ("camera",), ("lidar",))]
    assert all(h.returncode == 0 for h in helps) and "Figure 35" in helps[1].stdout
