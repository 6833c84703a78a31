"""LIDAR ranges are the ray-ground, ray-curb and ray-barrier distances (issue 8: within 1 cm),
checked against the SICK emulator's own closed-form road scene (hal.sick.emulator.scene) and
against plane intersections computed here."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hal.sick.emulator.scene import RoadScene, beam_azimuths, road_scan
from hal.sim.ground import GroundBuilder
from hal.sim.lidar import LidarSim
from hal.sim.rig import lidar_calibration
from tests.sim.worlds import straight_world


def _sim(tmp: Path, preset: str) -> tuple[LidarSim, tuple[float, float, float], float]:
    world = straight_world(tmp, preset, start={"s": 40.0, "lateral": -1.8})  # on the crown line
    ground = GroundBuilder(world, textured=False).build()
    sim = LidarSim(world, ground, lidar_calibration(world.scenario), seed=1)
    pose = world.start_pose()
    centre = 0.5 * (world.lanes[(1, 1)].points[:, 0].mean() + world.lanes[(1, 2)].points[:, 0].mean())
    return sim, pose, pose[0] - centre  # scanner offset from the road's centre line, + right


def test_flat_ground_ranges_are_ray_plane_distances(tmp_path: Path) -> None:
    sim, pose, _ = _sim(tmp_path, "beachwood")  # no curbs: every beam ends on z = 0
    ranges, pts, kind = sim.scan_clean(*pose)
    origin, dirs = sim.rays(*pose)
    expect = origin[2] / -dirs[:, 2]
    assert np.all(kind == 0)
    assert np.nanmax(np.abs(ranges - expect)) < 0.01
    assert np.allclose(pts[:, 2], 0.0, atol=1e-3)


def test_curb_and_barrier_ranges(tmp_path: Path) -> None:
    sim, pose, offset = _sim(tmp_path, "nqe")
    assert abs(offset) < 0.05
    cal = sim.calibration
    half = float(sim.world.lanes[(1, 1)].widths[0])  # two lanes: the curb faces are one lane out
    scene = RoadScene(height_m=cal.mount.z, pitch_deg=-cal.mount.pitch, road_half_width_m=half,
                      curb_height_m=sim.curb, lines_m=())
    az = beam_azimuths()
    ref, _ = road_scan(scene, az)
    ranges, pts, kind = sim.scan_clean(*pose)
    # Where a beam comes down: lateral distance (+ left) of its ground and curb-top points.
    b0, b1, bh = sim.barrier  # type: ignore[misc]
    drop = np.cos(az) * np.sin(np.radians(scene.pitch_deg))
    lateral_top = (cal.mount.z - sim.curb) / drop * np.abs(np.sin(az))
    before_barrier = lateral_top < half + b0 - 0.05
    assert before_barrier.sum() > 100 and (kind[before_barrier] > 0).sum() > 10
    err = np.abs(ranges[before_barrier] - ref[before_barrier])
    assert err.max() < 0.01, f"curb ranges off by up to {err.max():.4f} m"
    # Beyond: the barrier's face at |lateral| = half + b0, or its top at height bh.
    far = ~before_barrier
    t_face = (half + b0) / np.abs(np.sin(az[far]))
    z_face = cal.mount.z - t_face * drop[far]
    t_top = (cal.mount.z - bh) / drop[far]
    expect = np.where((z_face >= sim.curb) & (z_face <= bh), t_face, t_top)
    lateral_end = expect * np.abs(np.sin(az[far]))
    on_barrier = lateral_end <= half + b1 + 1e-6
    assert on_barrier.sum() > 5
    err = np.abs(ranges[far][on_barrier] - expect[on_barrier])
    assert err.max() < 0.01, f"barrier ranges off by up to {err.max():.4f} m"


def test_paint_reflects_brighter_than_asphalt(tmp_path: Path) -> None:
    sim, pose, _ = _sim(tmp_path, "nqe")
    refl = np.mean([sim.scan(*pose, k)[1].astype(float) for k in range(40)], axis=0)
    _, pts, kind = sim.scan_clean(*pose)
    surface = sim.ground.reflectivity_at(pts[:, :2])
    paint, road = surface >= 200, (surface < 70) & (kind == 0)
    assert paint.any() and road.any()
    assert refl[paint].mean() > refl[road].mean() + 80
