"""Simulator speed (issue 8): camera render cost per frame against one cv2.remap of the same
640x480 size from the same ground raster in this run, the five-camera rig at 15 Hz as a share
of one core (goal: under 40 %), and the LIDAR scan cost at 75 Hz. CPU time, OpenCV on one
thread. Prints one JSON object.

    python bench/sim.py [scenarios/plumbrook.yaml]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hal.sim.camera_backend import sensor_seed  # noqa: E402
from hal.sim.ground_cache import load_ground  # noqa: E402
from hal.sim.lidar import LidarSim  # noqa: E402
from hal.sim.pedestrians import place_pedestrians  # noqa: E402
from hal.sim.raised import raised_quads  # noqa: E402
from hal.sim.render import CameraRenderer  # noqa: E402
from hal.sim.rig import cameras, lidar_calibration  # noqa: E402
from hal.sim.scenario import load_scenario  # noqa: E402
from hal.sim.world import World  # noqa: E402

RATE_HZ = 15.0
LIDAR_HZ = 75.0
N = 60


def _best_of(fn, n: int, repeats: int = 3) -> float:
    """Median-of-repeats mean CPU seconds per call: a share of one core is CPU time, and the
    machine is shared, so wall time would count other processes' work."""
    runs = []
    for _ in range(repeats):
        t = time.process_time()
        for k in range(n):
            fn(k)
        runs.append((time.process_time() - t) / n)
    return float(np.median(runs))


def main() -> None:
    cv2.setNumThreads(1)  # one core, as each camera process would be given
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "scenarios" / "plumbrook.yaml"
    world = World(load_scenario(path))
    t0 = time.perf_counter()
    ground = load_ground(world)
    ground_s = time.perf_counter() - t0
    sc = world.scenario
    # A drive: consecutive frames 1/15 s apart at the scenario's speed, through a curve.
    along = 40.0 + np.arange(N) * sc.speed / RATE_HZ
    poses = [(*world.route.curve.at(s), world.route.curve.heading_at(s)) for s in along]
    # Baseline: one remap of 640x480 from the raster, maps prepared beforehand.
    rng = np.random.default_rng(0)
    gx, gy = ground.geometry.width, ground.geometry.height
    maps = [(rng.uniform(0, gx - 1, (480, 640)).astype(np.float32),
             rng.uniform(0, gy - 1, (480, 640)).astype(np.float32)) for _ in range(4)]
    # A coherent map (a shifted grid) like a real view, not random access.
    jj, ii = np.mgrid[0:480, 0:640].astype(np.float32)
    coherent = [(ii * 1.5 + (gx / 2 - 480) + 7 * k, jj * 1.5 + (gy / 2 - 360)) for k in range(4)]
    remap_s = _best_of(lambda k: cv2.remap(ground.bgr, *coherent[k % 4], cv2.INTER_LINEAR), N)
    remap_random_s = _best_of(lambda k: cv2.remap(ground.bgr, *maps[k % 4], cv2.INTER_LINEAR), N)
    per_camera = {}
    people, raised = place_pedestrians(world), raised_quads(world)  # as the sim: backend renders
    for cam_id, rig in cameras(sc).items():
        r = CameraRenderer(rig, ground, sc.lighting, sensor_seed(sc.seeds.sensors, cam_id),
                           pedestrians=people, raised=raised)
        r.render(*poses[0], 0)
        per_camera[cam_id] = _best_of(lambda k, r=r: r.render(*poses[k % N], k), N)
    front = per_camera["front_center"]
    rig_s = sum(per_camera.values())
    sim = LidarSim(world, ground, lidar_calibration(sc), sc.seeds.sensors)
    lidar_s = _best_of(lambda k: sim.scan(*poses[k % N], k), 20)
    print(json.dumps({
        "scenario": str(path),
        "raster_cells": gx * gy,
        "ground_load_or_build_s": round(ground_s, 3),
        "remap_640x480_ms": round(remap_s * 1e3, 3),
        "remap_640x480_random_access_ms": round(remap_random_s * 1e3, 3),
        "render_front_center_ms": round(front * 1e3, 3),
        "render_over_remap": round(front / remap_s, 2),
        "render_ms_per_camera": {k: round(v * 1e3, 3) for k, v in per_camera.items()},
        "five_cameras_15hz_core_share": round(rig_s * RATE_HZ, 3),
        "five_cameras_15hz_in_remaps_per_s": round(rig_s * RATE_HZ / remap_s, 1),
        "goal_core_share": 0.40,
        "meets_goal": bool(rig_s * RATE_HZ < 0.40),
        "lidar_scan_ms": round(lidar_s * 1e3, 3),
        "lidar_over_remap": round(lidar_s / remap_s, 2),
        "lidar_75hz_core_share": round(lidar_s * LIDAR_HZ, 3),
    }))


if __name__ == "__main__":
    main()
