"""Same seeds, same frames and scans; another seed, other noise (issue 8)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hal.sim.camera_backend import sensor_seed
from hal.sim.ground import GroundBuilder
from hal.sim.lidar import LidarSim
from hal.sim.render import CameraRenderer
from hal.sim.rig import cameras, lidar_calibration
from tests.sim.worlds import straight_world


def _frames_and_scans(tmp: Path, seed: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    world = straight_world(tmp, "nqe", start={"s": 30.0}, seeds={"world": 5, "gps": 6, "sensors": seed},
                           ground={"resolution": 0.08, "margin": 6.0})
    ground = GroundBuilder(world).build()
    pose = world.start_pose()
    frames = []
    for cam_id, rig in cameras(world.scenario).items():
        r = CameraRenderer(rig, ground, world.scenario.lighting, sensor_seed(seed, cam_id))
        frames += [r.render(pose[0], pose[1] + k * 0.5, pose[2], k)[0] for k in range(3)]
    sim = LidarSim(world, ground, lidar_calibration(world.scenario), seed)
    scans = [np.concatenate([r, f.astype(float)]) for r, f in (sim.scan(*pose, k) for k in range(3))]
    return frames, scans


@pytest.fixture(scope="module")
def seed3(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[np.ndarray], list[np.ndarray]]:
    return _frames_and_scans(tmp_path_factory.mktemp("seed3"), 3)


def test_same_seeds_same_output(tmp_path: Path, seed3) -> None:
    fa, sa = seed3
    fb, sb = _frames_and_scans(tmp_path, 3)  # built again from scratch: a new world, raster, sensors
    assert all(np.array_equal(x, y) for x, y in zip(fa, fb, strict=True))
    assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(sa, sb, strict=True))


def test_another_sensor_seed_changes_noise_only(tmp_path: Path, seed3) -> None:
    fa, sa = seed3
    fb, sb = _frames_and_scans(tmp_path, 4)
    diffs = [np.abs(x.astype(int) - y.astype(int)).mean() for x, y in zip(fa, fb, strict=True)]
    assert all(0 < d < 8 for d in diffs)  # the same scene under other sensor noise
    assert not np.array_equal(sa[0], sb[0], equal_nan=True)


def test_frames_differ_along_the_drive(seed3) -> None:
    fa, _ = seed3
    assert np.abs(fa[0].astype(int) - fa[2].astype(int)).mean() > 3  # moved 1 m: the ground moved
