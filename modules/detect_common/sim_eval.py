"""Accuracy and confidence of every detector on synthetic drives (issue 9 acceptance).

    python -m modules.detect_common.sim_eval [--frames 200] [--detectors a,b] [--scenes s,t]

prints one JSON object: per detector and scene, the lateral error of true detections at 5-20 m
(median, p95), false lines (> 50 cm from every true line) per frame, the confidence
distribution, and how often each true line was found. Uses the synthetic renderer
(detect_common.synthetic); the simulator's presets replace it once hal/sim renders cameras.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from modules.detect_common.catalog import DETECTORS
from modules.detect_common.drive import CAMERA_SCENES, LIDAR_SCENES, scene_lidar, scene_road
from modules.detect_common.evaluate import Accuracy
from modules.detect_common.synthetic import (
    GroundGrid,
    dexter_camera,
    lidar_scan,
    render,
    road_lidar,
    side_camera,
)
from modules.lanegeom import Fit
from modules.lidar_road.core import LidarRoad, motion_between
from topics.messages.lines import RoadContext

CAMERA_WORKS = {
    "edge_crawler": ("nqe", "plumbrook"), "rake_edge": ("nqe",), "color_roadbed": ("plumbrook",),
    "texture_road": ("plumbrook",), "side_camera": ("plumbrook",),
}
CAMERA_WEAK = {
    "edge_crawler": (), "rake_edge": ("nqe_shadows",), "color_roadbed": ("paved_border", "wide"),
    "texture_road": ("paved_border", "nqe_shadows"), "side_camera": ("paved_border",),
}


def evaluate_camera(detector: str, scene: str, frames: int, context: bool = False) -> dict:
    core_cls, params_cls = DETECTORS[detector].load()
    core = core_cls(params_cls())
    if detector == "side_camera":
        cal = side_camera(left=True).calibration("side_left")
    else:
        cal = dexter_camera().calibration("front_center")
    grid = GroundGrid(cal)
    acc = Accuracy()
    for k in range(frames):
        road = scene_road(scene, k)
        ctx = RoadContext(stamp=k, lane_width=3.6 if scene != "wide" else 7.0, num_lanes=2) if context else None
        det = core.detect(render(road, grid, k), cal, ctx)
        truth = road.truth_lines() + road.truth_edges()
        if detector == "side_camera":  # the left camera sees the left edge only
            truth = [t for t in truth if float(t.x_at(2.0)) < 0]
        acc.add(det.fits, truth)
    return acc.summary() | {"found": {str(k): v / frames for k, v in sorted(acc.found.items())}}


def evaluate_lidar(scene: str, frames: int, scans_per_frame: int = 7) -> dict:
    """LIDAR at 75 Hz, lines read at about 10 Hz: `scans_per_frame` scans between reads."""
    cal = road_lidar()
    core = LidarRoad()
    world = scene_lidar(scene)
    rng = np.random.default_rng(0)
    acc = Accuracy()
    truth = [Fit(0.0, 0.0, x, valid_length=60.0) for x in (world.left, world.right, *world.paint_x)]
    for _ in range(frames):
        for _scan in range(scans_per_frame):
            core.add(lidar_scan(world, cal, rng), cal, motion_between(10.0, 0.0, 1 / 75))
        det = core.fit()
        acc.add(det.fits, truth, near=-5.0, far=7.0)
    return acc.summary() | {"found": {str(k): v / frames for k, v in sorted(acc.found.items())}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--detectors", default=",".join(DETECTORS))
    ap.add_argument("--context", action="store_true", help="give the detectors a road context (lane width)")
    args = ap.parse_args(argv)
    out: dict = {"frames": args.frames, "scenes": CAMERA_SCENES | LIDAR_SCENES, "results": {}}
    for name in args.detectors.split(","):
        res = {}
        if name == "lidar_road":
            for scene in LIDAR_SCENES:
                res[scene] = evaluate_lidar(scene, args.frames)
        else:
            for scene in CAMERA_WORKS[name] + CAMERA_WEAK[name]:
                res[scene] = evaluate_camera(name, scene, args.frames, args.context)
                res[scene]["case"] = "works" if scene in CAMERA_WORKS[name] else "weak"
        out["results"][name] = res
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
