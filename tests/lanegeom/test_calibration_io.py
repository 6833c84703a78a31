"""Calibration YAML files: round trip and errors that name file, line and value."""

import numpy as np
import pytest

from modules.lanegeom.calibration_io import (
    CalibrationError,
    calibration_problems,
    load_calibration,
    load_calibration_as,
    parse_calibration,
    save_calibration,
)
from modules.lanegeom.camera import Intrinsics, PinholeCamera
from modules.lanegeom.lidar import LidarCalibration
from modules.lanegeom.rotation import Mount


def test_camera_and_lidar_round_trip(tmp_path):
    cam = PinholeCamera(Intrinsics.from_lens(4.5, (3.6, 2.7), (640, 480)), Mount(y=2.0, z=1.8, pitch=-9.0), (640, 480))
    cal = cam.calibration("front_left")
    cal.distortion = np.array([-0.2, 0.05, 0.0, 0.0, 0.0])
    cal.residuals = {"rms_px": 0.4}
    save_calibration(cal, tmp_path / "c.yaml")
    back = load_calibration(tmp_path / "c.yaml")
    assert back.calibration_id == "front_left" and back.size == (640, 480) and back.mount == cal.mount
    assert np.allclose(back.ground_from_image, cal.ground_from_image, rtol=1e-15)
    assert np.allclose(back.distortion, cal.distortion) and back.residuals == {"rms_px": 0.4}
    lid = LidarCalibration("road", Mount(y=2.1, z=1.0, pitch=-8.0))
    save_calibration(lid, tmp_path / "l.yaml")
    assert load_calibration(tmp_path / "l.yaml") == lid


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("calibration_id: x\nkind: camera\nimage_size: [640, 480]\nground_from_image: [[1, 0], [0, 1]]\n",
         "f.yaml:4: ground_from_image: expected shape [3, 3], got [[1, 0], [0, 1]]"),
        ("calibration_id: x\nkind: camera\nimage_size: [640, oops]\n", "f.yaml:3: image_size: expected numbers, got [640, 'oops']"),
        ("calibration_id: x\nkind: radar\n", "f.yaml:2: kind must be camera or lidar, got 'radar'"),
        ("kind: lidar\nmount: {x: 1}\n", "f.yaml:1: missing required field 'calibration_id'"),
        ("calibration_id: x\nkind: lidar\nmount: {x: 1, heave: 2}\n", "f.yaml:3: mount: unknown keys ['heave']"),
        ("calibration_id: x\n  bad: [\n", "f.yaml:2: not valid YAML"),
    ],
)
def test_errors_name_file_line_and_value(text, message):
    with pytest.raises(CalibrationError) as err:
        parse_calibration(text, "f.yaml")
    assert str(err.value).startswith(message)


def test_missing_file(tmp_path):
    with pytest.raises(CalibrationError, match="nope.yaml: cannot read"):
        load_calibration(tmp_path / "nope.yaml")


def test_a_calibration_of_the_wrong_kind_is_named(tmp_path):
    from modules.lanegeom.camera import CameraCalibration

    save_calibration(LidarCalibration("road", Mount(y=2.1, z=1.0, pitch=-8.0)), tmp_path / "l.yaml")
    assert load_calibration_as(tmp_path / "l.yaml", LidarCalibration).calibration_id == "road"
    with pytest.raises(CalibrationError, match="l.yaml: is a LIDAR calibration, a camera one is needed"):
        load_calibration_as(tmp_path / "l.yaml", CameraCalibration)
    assert calibration_problems(tmp_path / "l.yaml", LidarCalibration) == []
    assert calibration_problems(tmp_path / "gone.yaml", CameraCalibration)[0].endswith(
        "gone.yaml: cannot read: No such file or directory")


def test_intrinsics_only_calibration_has_no_ground(tmp_path):
    from modules.lanegeom.camera import CameraCalibration

    cal = CameraCalibration("cam", (1280, 720), None, np.diag([1000.0, 1000.0, 1.0]), np.zeros(5))
    save_calibration(cal, tmp_path / "k.yaml")
    back = load_calibration(tmp_path / "k.yaml")
    assert back.ground_from_image is None and np.allclose(back.camera_matrix, cal.camera_matrix)
    with pytest.raises(ValueError, match="no ground homography"):
        back.image_to_ground(np.array([[10.0, 700.0]]))
