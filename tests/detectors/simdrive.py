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

from hal.sim.ground import GroundRaster, paint_lines
from hal.sim.ground_cache import load_ground
from hal.sim.lidar import LidarSim
from hal.sim.render import CameraRenderer
from hal.sim.rig import cameras, lidar_calibration
from hal.sim.runner import run_lockstep
from hal.sim.scenario import load_scenario
from hal.sim.world import World, right_normals, smooth_noise
from modules.detect_common.catalog import DETECTORS
from modules.lanegeom import Fit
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
# They find where the pavement ends (kind road_edge).
REGION_DETECTORS = ("color_roadbed", "texture_road", "side_camera")


def true_polylines(world: World) -> list[np.ndarray]:
    """Every painted stripe's centre and every lane's two edges, (n, 2) east/north."""
    lines = [p.points for p in paint_lines(world)]
    for lane in world.lanes.values():
        lines += list(lane.edges())
    return lines


def pavement_edges(world: World, ground: GroundRaster) -> list[np.ndarray]:
    """Each lane's outer edges where the pavement visibly ends, (n, 2) east/north.

    hal.sim draws an overgrown road (plumbrook, beachwood) narrower than its lanes, its edge
    moved in by a smooth `edge_ragged` profile and wandering with blotchy creeping grass
    (hal/sim/ground.py `_road`, `_stripe`). The ground's reflectivity raster carries the road
    mask without the colour grain, so along each edge point's normal (1 m either side) the
    visible edge is the span's start plus how much of it is road (each sample's share from
    shoulder to road reflectivity). That edge, not the lane's, is what the region detectors
    (6.2-6.4) see. Where the span shows no edge (all road at a junction, or a lane the ground
    raster leaves out), the drawn profile stands in. Inner edges (between lanes) stay the lane
    edges.
    """
    out = []
    offs = np.arange(-1.0, 1.0, 0.02) + 0.01
    for lane in world.lanes.values():
        pre = lane.preset
        r_in, r_out = float(pre.road.reflectivity), float(pre.shoulder.reflectivity)
        n = right_normals(lane.points)
        left, right = lane.edges()
        seed = lane.id.a * 1000 + lane.id.b
        drawn = -pre.edge_ragged * (0.5 + 0.5 * smooth_noise(lane.curve.s, 9.0, seed)) * (
            0.6 + 0.4 * smooth_noise(lane.curve.s, 2.3, seed + 1))
        for edge, inner, outward in ((left, lane.left_inner, -n), (right, lane.right_inner, n)):
            if pre.edge_ragged <= 0 or abs(r_in - r_out) < 5:
                out.append(edge)
                continue
            pts = edge[:, None, :] + outward[:, None, :] * offs[None, :, None]
            refl = _bilinear(ground, pts.reshape(-1, 2)).reshape(len(edge), len(offs))
            share = np.clip((refl - r_out) / (r_in - r_out), 0.0, 1.0)
            # Road from 1 m inside: the visible edge lies `sum(share) * step` from there.
            road = share.sum(axis=1) * 0.02
            move = np.where((road > 0.1) & (road < 1.9), road - 1.0, drawn)
            move = np.where(inner, 0.0, move)
            out.append(edge + outward * move[:, None])
    return out


def _bilinear(ground: GroundRaster, en: np.ndarray) -> np.ndarray:
    """The reflectivity raster at (n, 2) east/north points, bilinear."""
    c = ground.geometry.to_cells(en)
    img = ground.reflectivity.astype(np.float32)
    x = np.clip(c[:, 0], 0, img.shape[1] - 1.001)
    y = np.clip(c[:, 1], 0, img.shape[0] - 1.001)
    x0, y0 = x.astype(int), y.astype(int)
    fx, fy = x - x0, y - y0
    return ((img[y0, x0] * (1 - fx) + img[y0, x0 + 1] * fx) * (1 - fy)
            + (img[y0 + 1, x0] * (1 - fx) + img[y0 + 1, x0 + 1] * fx) * fy)


def truth_for(detector: str, world: World, ground: GroundRaster) -> list[np.ndarray]:
    """Paint and lane edges; for the road-region detectors the pavement's edges instead of the
    lanes' (inner lane edges are the same in both)."""
    if detector in REGION_DETECTORS:
        return [p.points for p in paint_lines(world)] + pavement_edges(world, ground)
    return true_polylines(world)


def to_local(en: np.ndarray, east: float, north: float, heading_deg: float) -> np.ndarray:
    h = np.radians(heading_deg)
    d = en - np.array([east, north])
    fwd = np.array([np.sin(h), np.cos(h)])
    right = np.array([np.cos(h), -np.sin(h)])
    return np.column_stack([d @ right, d @ fwd])


def polyline_distance(pts: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance of each point to a polyline (nearest segment)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(np.einsum("psk,sk->ps", pts[:, None, :] - a[None], ab) / np.maximum((ab**2).sum(1), 1e-12), 0, 1)
    proj = a[None] + t[..., None] * ab[None]
    return np.sqrt(((pts[:, None, :] - proj) ** 2).sum(-1)).min(axis=1)


class Score:
    def __init__(self, near: float = 5.0, far: float = 20.0) -> None:
        self.near, self.far = near, far
        self.errors: list[float] = []
        self.conf: list[float] = []
        self.false_conf: list[float] = []
        self.frames = 0
        self.matched_frames = 0

    def add(self, fits: list[Fit], truth_local: list[np.ndarray]) -> None:
        self.frames += 1
        lines = []
        for ln in truth_local:
            keep = (ln[:, 1] > self.near - 15) & (ln[:, 1] < self.far + 15) & (np.abs(ln[:, 0]) < 30)
            if keep.sum() >= 2:
                lines.append(ln[keep])
        matched = False
        for f in fits:
            self.conf.append(f.strength)
            y = np.arange(max(self.near, f.start), min(self.far, f.valid_length) + 1e-9, 1.0)
            if y.size == 0 or not lines:
                continue
            pts = np.column_stack([f.x_at(y), y])
            dist = min((polyline_distance(pts, ln) for ln in lines), key=lambda d: float(d.mean()))
            if float(dist.max()) > 0.5:
                self.false_conf.append(f.strength)
            else:
                self.errors += dist.tolist()
                matched = True
        self.matched_frames += matched

    def summary(self) -> dict:
        e, c = np.asarray(self.errors), np.asarray(self.conf)
        q = lambda a, p: round(float(np.percentile(a, p)), 3) if a.size else None  # noqa: E731
        return {"frames": self.frames, "median_m": q(e, 50), "p95_m": q(e, 95),
                "false_per_frame": round(len(self.false_conf) / max(self.frames, 1), 3),
                "frames_with_a_true_line": round(self.matched_frames / max(self.frames, 1), 3),
                "confidence": {"p50": q(c, 50), "p90": q(c, 90), "max": q(c, 100)},
                "false_confidence": {"p50": q(np.asarray(self.false_conf), 50),
                                     "max": q(np.asarray(self.false_conf), 100)}}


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
    score = Score(*((0.0, 8.0) if detector == "side_camera" else (5.0, 20.0)))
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
    score = Score(-5.0, 7.0)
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
