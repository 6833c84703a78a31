"""Simulated scans through the real SICK chain: LidarSim -> the LMS291 emulator on a real
pseudo-terminal -> the hal.sick driver (issue 8 acceptance)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from hal.sick.driver import DriverConfig, SickDriver
from hal.sick.emulator.runner import Emulator
from hal.sim.ground import GroundBuilder
from hal.sim.lidar import LidarSim, ScanFeed
from hal.sim.rig import lidar_calibration
from tests.sim.worlds import straight_world


def test_driver_reads_sim_scans_over_a_pty(tmp_path: Path) -> None:
    world = straight_world(tmp_path, "nqe", start={"s": 40.0})
    sim = LidarSim(world, GroundBuilder(world).build(), lidar_calibration(world.scenario), seed=2)
    pose = world.start_pose()
    clean, _, kind = sim.scan_clean(*pose)
    link = tmp_path / "lms"
    with Emulator(link, source=ScanFeed(sim, lambda: pose)):
        drv = SickDriver(DriverConfig(port=str(link), baud=38400))
        try:
            drv.connect()
            got = []
            end = time.monotonic() + 10.0
            while len(got) < 3 and time.monotonic() < end:
                got += drv.read(0.1)
        finally:
            drv.close()
    assert len(got) >= 3, "the driver received no scans"
    ok = np.isfinite(clean)
    assert (kind[ok] > 0).any()  # the curbs are in the scan
    for ev in got:
        r = ev.scan.ranges_m.astype(float)
        assert np.isfinite(r[ok]).all()
        assert np.abs(r[ok] - clean[ok]).max() < 0.06  # 1 cm noise, 1 cm steps on the wire
    refl = np.mean([ev.scan.reflectivity.astype(float) for ev in got], axis=0)
    _, pts, _ = sim.scan_clean(*pose)
    surface = sim.ground.reflectivity_at(pts[:, :2])
    paint, road = surface >= 200, (surface < 70) & (kind == 0)
    assert refl[paint].mean() > refl[road].mean() + 60  # the painted lines stand out
