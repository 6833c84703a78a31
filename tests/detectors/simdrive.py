"""The detectors on hal.sim's presets (issue 9 acceptance): a lockstep drive of a scenario,
DEXTER's cameras rendered by hal.sim, LIDAR scans by its LidarSim, and each detection compared
with the world's true lines (every painted stripe and every lane edge, as polylines).

    python -m tests.detectors.simdrive [--frames 200] [--only rake_edge:nqe,lidar_road:nqe]

prints one JSON object: per detector and scenario, lateral error at 5-20 m of detections within
50 cm of a true line (median, p95), false lines (farther than 50 cm) per frame, and the
confidence distribution of all lines and of the false ones. It lives under tests/ because
modules may not import hal.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hal.sim.detector_score import Score, score_window, to_local, true_polylines, truth_for
from hal.sim.ground_cache import load_ground
from hal.sim.lidar import LidarSim
from hal.sim.render import CameraRenderer
from hal.sim.rig import cameras, lidar_calibration
from hal.sim.runner import run_lockstep
from hal.sim.scenario import load_scenario
from hal.sim.world import World
from modules.detect_common.catalog import DETECTORS
from modules.lidar_road.core import LidarRoad, motion_between
from tests.conftest import REPO
from topics.messages import LidarScan
from topics.messages.lines import RoadContext

SCENARIOS = REPO / "scenarios"
# Where the thesis says each works, and where it is weak (6.1-6.5, 10).
CASES = {
    # 10.3-10.4: "generally poor" on Beachwood's rough edges, Plumbrook "similar to Beachwood".
    "edge_crawler": {"works": ["nqe"], "weak": ["quad", "plumbrook"]},
    "rake_edge": {"works": ["nqe"], "weak": ["beachwood"]},
    "color_roadbed": {"works": ["plumbrook", "beachwood"], "weak": ["quad"]},
    "texture_road": {"works": ["plumbrook", "beachwood"], "weak": ["nqe"]},
    "side_camera": {"works": ["plumbrook"], "weak": ["quad"]},
    "lidar_road": {"works": ["nqe"], "weak": ["plumbrook"]},
}
def camera_eval(detector: str, scenario: str, frames: int, overlay_dir: Path | None = None,
                overrides: dict | None = None, motion: bool = True) -> dict:
    world = World(load_scenario(SCENARIOS / f"{scenario}.yaml"))
    # The region detectors need the whole road in view: the widest front lens (4.5 mm).
    cam = {"side_camera": "side_right", "color_roadbed": "front_left", "texture_road": "front_left"}.get(
        detector, "front_center")
    ground = load_ground(world)
    renderer = CameraRenderer(cameras(world.scenario)[cam], ground, world.scenario.lighting, 7)
    cal = renderer.calibration
    core_cls, p_cls = DETECTORS[detector].load()
    params = ({"side": "right"} if detector == "side_camera" else {}) | (overrides or {})
    core = core_cls(p_cls(**params))
    poses = run_lockstep(world).poses
    step = max(1, len(poses) // frames)
    truth = truth_for(detector, world, ground)
    score = Score(*score_window(detector))
    last = None
    for k, pose in enumerate(poses[::step][:frames]):
        img, _ = renderer.render(pose.x, pose.y, pose.heading, k)
        track = getattr(core, "track", None)
        if motion and track is not None and last is not None:
            # The vehicle's motion since the last frame, as a node would dead-reckon it.
            (dx, dy), = to_local(np.array([[pose.x, pose.y]]), last.x, last.y, last.heading)
            track.move(float(dx), float(dy), float(np.radians(pose.heading - last.heading)))
        last = pose
        # The Road Tracker's context carries the lane width (8.1); nothing else of it is used.
        ctx = RoadContext(stamp=pose.stamp, lane_width=pose.lane_width, num_lanes=2)
        det = core.detect(img, cal, ctx)
        local = [to_local(t, pose.x, pose.y, pose.heading) for t in truth]
        score.add(det.fits, local)
        if overlay_dir is not None and k == frames // 2:
            save_overlay(img, cal, det, local, overlay_dir / f"sim_{scenario}_{detector}.jpg", f"{detector} {scenario}")
    return score.summary()


def save_overlay(img: np.ndarray, cal, det, truth_local: list[np.ndarray], path: Path, title: str) -> None:
    """The detector's overlay with the true lines in cyan."""
    import cv2

    from modules.detect_common.overlay import draw_overlay

    out = draw_overlay(img, cal, det, title=title + " (cyan: truth)")
    for ln in truth_local:
        m = (ln[:, 1] > 0.5) & (ln[:, 1] < 60)
        if m.sum() >= 2:
            ij = cal.ground_to_image(ln[m])
            ij = ij[np.all(np.isfinite(ij), axis=1)]
            cv2.polylines(out, [np.round(ij).astype(np.int32).reshape(-1, 1, 2)], False, (255, 255, 0), 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), out, [cv2.IMWRITE_JPEG_QUALITY, 88])


def lidar_eval(scenario: str, frames: int) -> dict:
    """75 Hz scans between 10 Hz reads, poses interpolated along the lockstep run."""
    world = World(load_scenario(SCENARIOS / f"{scenario}.yaml"))
    cal = lidar_calibration(world.scenario)
    sim = LidarSim(world, load_ground(world), cal, 11)
    run = run_lockstep(world)
    core = LidarRoad()
    truth = true_polylines(world)
    score = Score(*score_window("lidar_road"))
    k = 0
    for i in range(min(frames, len(run.poses) - 1)):
        a, b, st = run.poses[i], run.poses[i + 1], run.states[i]
        for j in range(7):
            f = j / 7
            e, n = a.x + f * (b.x - a.x), a.y + f * (b.y - a.y)
            h = a.heading + f * (((b.heading - a.heading) + 180) % 360 - 180)
            ranges, refl = sim.scan(e, n, h, k)
            k += 1
            flags = np.where(np.isfinite(ranges), 0, 0x1FFF).astype(np.uint16)
            scan = LidarScan(stamp=k, ranges=ranges.astype(np.float32), flags=flags, reflectivity=refl,
                             start_angle=sim_start(), resolution=sim_step())
            core.add(scan, cal, motion_between(st.speed, st.yaw_rate, 1 / 70))
        score.add(core.fit().fits, [to_local(t, b.x, b.y, b.heading) for t in truth])
    return score.summary()


def sim_start() -> float:
    from hal.sim.lidar import START_DEG

    return float(START_DEG)


def sim_step() -> float:
    from hal.sim.lidar import STEP_DEG

    return float(STEP_DEG)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--only", default="", help="detector:scenario pairs, comma separated")
    ap.add_argument("--params", type=json.loads, default={},
                    help='JSON of parameter overrides for every camera detector run, e.g. \'{"track_age": 0}\'')
    ap.add_argument("--no-motion", action="store_true",
                    help="do not give the region detectors' own-result tracking the vehicle's motion between frames")
    ap.add_argument("--overlays", type=Path, help="write the middle frame's overlay of each camera pair here")
    args = ap.parse_args(argv)
    pairs = [tuple(p.split(":")) for p in args.only.split(",") if p] or [
        (d, s) for d, c in CASES.items() for s in c["works"] + c["weak"]]
    out: dict = {"frames": args.frames, "results": {}}
    for det, scen in pairs:
        case = "works" if scen in CASES[det]["works"] else "weak"
        res = lidar_eval(scen, args.frames) if det == "lidar_road" else camera_eval(det, scen, args.frames,
                                                                                   args.overlays, args.params,
                                                                                   not args.no_motion)
        out["results"].setdefault(det, {})[scen] = res | {"case": case}
        print(json.dumps({det: {scen: out["results"][det][scen]}}), flush=True)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
