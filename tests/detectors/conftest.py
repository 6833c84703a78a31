"""Fixtures of the detector tests: a loopback bus hub, and synthetic calibrations on disk."""

from __future__ import annotations

from pathlib import Path

import pytest

from modules.detect_common.synthetic import dexter_camera, road_lidar
from modules.lanegeom import save_calibration


@pytest.fixture
def front_cal_file(tmp_path: Path) -> Path:
    path = tmp_path / "front_center.yaml"
    save_calibration(dexter_camera().calibration("front_center"), path)
    return path


@pytest.fixture
def lidar_cal_file(tmp_path: Path) -> Path:
    path = tmp_path / "road_lidar.yaml"
    save_calibration(road_lidar(), path)
    return path
