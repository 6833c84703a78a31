"""Benchmark of the road detectors (thesis 6, 7): prints one JSON object.

Time per 640x480 frame of each camera detector, and of all camera detectors of one cycle of
the five-camera rig, on one core (cv2.setNumThreads(1)). Every figure is also given as a ratio
to `cv2.Canny` on the same frames, measured interleaved in the same run. Goal: one rig cycle
under 40 ms.

`cycle` is the rig DEXTER's manifest runs: every camera detector of `manifests/dexter.yaml`
whose camera is one of the five lane cameras, built by its node class from its manifest params
(today: Edge Crawler on front_center; Rake Edge, Color Roadbed and Texture on front_left; Rake
Edge on front_right, the IPD's; Side Camera on each side camera; the IR camera's Color Roadbed
is a sixth camera and is left out). `cycle_ec_all_front` is a heavier assignment an earlier
version timed: the Edge Crawler on all three front cameras, Rake Edge, Color Roadbed and Texture
on one, Side Camera on both sides. `rig` lists the assignment timed. The LIDAR detector is timed
per scan against `np.sort` of the scan's ranges (a trivial per-scan cost).

Frames: synthetic DEXTER-camera renders of a painted road (clean), and the Udacity road frames
resized to 640x480 (real, noisy: hills, trees, cars). Every front camera of the rig gets the
same front frames.

    python bench/detectors.py [--rounds 5]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from dexlaunch.manifest.load import load_manifest  # noqa: E402
from modules.color_roadbed import ColorRoadbed  # noqa: E402
from modules.detect_common.drive import scene_lidar, scene_road  # noqa: E402
from modules.detect_common.synthetic import (  # noqa: E402
    GroundGrid,
    dexter_camera,
    lidar_scan,
    render,
    road_lidar,
    side_camera,
)
from modules.edge_crawler import EdgeCrawler  # noqa: E402
from modules.lanegeom import CameraCalibration, load_calibration  # noqa: E402
from modules.lidar_road.core import LidarRoad, motion_between  # noqa: E402
from modules.rake_edge import RakeEdge  # noqa: E402
from modules.side_camera import SideCamera, SideCameraParams  # noqa: E402
from modules.texture_road import TextureRoad  # noqa: E402
from topics.runtime.entry import load_entry  # noqa: E402

UDACITY = REPO.parent / "shared" / "data" / "udacity-calibration" / "test_images"
UDACITY_CAL = REPO / "modules" / "lanegeom" / "data" / "udacity.yaml"
MANIFEST = REPO / "manifests" / "dexter.yaml"
LANE_CAMERAS = ("front_left", "front_center", "front_right", "side_left", "side_right")

Detect = Callable[[np.ndarray, CameraCalibration, object], object]


def manifest_rig(path: Path = MANIFEST) -> list[tuple[str, str, Detect]]:
    """(module name, camera, detect) of every camera detector the manifest runs on a lane camera.

    Each core is built by its node class from the module's manifest params (make_core), so the
    bench times exactly what the manifest runs.
    """
    rig = []
    for m in load_manifest(path, entries=False).modules:
        if not m.entry.startswith("modules.") or m.params.get("camera") not in LANE_CAMERAS:
            continue
        node = load_entry(m.entry)
        if not hasattr(node, "make_core"):
            continue
        rig.append((m.name, str(m.params["camera"]), node.make_core(node.Params.model_validate(m.params)).detect))
    return rig


Views = dict[str, tuple[list[np.ndarray], CameraCalibration]]


def frame_sets() -> dict[str, Views]:
    """Per set: frames + calibration of the front cameras and of each side camera."""
    front = dexter_camera().calibration("front_center")
    synth_f = [render(scene_road("nqe", k), GroundGrid(front), k) for k in range(8)]
    sides: Views = {}
    for cam in ("side_left", "side_right"):
        cal = side_camera(left=cam == "side_left").calibration(cam)
        sides[cam] = ([render(scene_road("plumbrook", k), GroundGrid(cal), k) for k in range(8)], cal)
    sets = {"synthetic": {"front": (synth_f, front), **sides}}
    if UDACITY_CAL.exists() and UDACITY.is_dir():
        real = [cv2.resize(cv2.imread(str(p)), (640, 480), interpolation=cv2.INTER_AREA)
                for p in sorted(UDACITY.glob("*.jpg"))]
        sets["udacity"] = {"front": (real, load_calibration(UDACITY_CAL)), **sides}
    return sets


def view_of(camera: str) -> str:
    """The frames a camera's detectors read: each side camera its own, every front camera the
    shared front frames."""
    return camera if camera.startswith("side") else "front"


def canny(img: np.ndarray, _cal: object = None, _ctx: object = None) -> object:
    return cv2.Canny(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY), 50, 150)


def time_per_frame(fn, frames: list[np.ndarray], cal: CameraCalibration) -> float:
    t0 = time.perf_counter()
    for f in frames:
        fn(f, cal, None)
    return (time.perf_counter() - t0) / len(frames)


def time_rig(rig: list[tuple[str, str, Detect]], views: Views, cycles: int) -> float:
    """Seconds per cycle of running every detector of `rig` on its camera's frame."""
    t0 = time.perf_counter()
    for k in range(cycles):
        for _name, camera, fn in rig:
            frames, cal = views[view_of(camera)]
            fn(frames[k % len(frames)], cal, None)
    return (time.perf_counter() - t0) / cycles


def bench_set(views: Views, rig: list[tuple[str, str, Detect]], rounds: int) -> dict:
    (front, fcal), (side, scal) = views["front"], views["side_left"]
    dets = {
        "edge_crawler": EdgeCrawler().detect, "rake_edge": RakeEdge().detect,
        "color_roadbed": ColorRoadbed().detect, "texture_road": TextureRoad().detect,
    }
    side_det = SideCamera(SideCameraParams(side="left")).detect
    # The heavier assignment earlier rounds timed: one core each, the same front frames.
    ec_all_front = ([("edge_crawler", "front", dets["edge_crawler"])] * 3
                    + [(n, "front", dets[n]) for n in ("rake_edge", "color_roadbed", "texture_road")]
                    + [("side_camera", "side_left", side_det)] * 2)
    for fn in [*dets.values(), canny]:  # warm up (ground tables, caches)
        fn(front[0], fcal, None)
    side_det(side[0], scal, None)
    time_rig(rig, views, 1)
    samples: dict[str, list[float]] = {
        k: [] for k in [*dets, "side_camera", "canny", "cycle", "cycle_ec_all_front"]}
    for _ in range(rounds):
        # Interleaved: the baseline runs between the detectors, so load changes hit both.
        samples["canny"].append(time_per_frame(canny, front, fcal))
        for name, fn in dets.items():
            samples[name].append(time_per_frame(fn, front, fcal))
        samples["side_camera"].append(time_per_frame(side_det, side, scal))
        samples["canny"].append(time_per_frame(canny, front, fcal))
        samples["cycle"].append(time_rig(rig, views, len(front)))
        samples["cycle_ec_all_front"].append(time_rig(ec_all_front, views, len(front)))
    med = {k: float(np.median(v)) for k, v in samples.items()}
    base = med["canny"]
    out = {k: {"ms": round(v * 1e3, 3), "vs_canny": round(v / base, 2)} for k, v in med.items() if k != "canny"}
    out["canny_ms"] = round(base * 1e3, 3)
    out["cycle_under_40ms"] = med["cycle"] * 1e3 < 40.0
    out["cycle_ec_all_front_under_40ms"] = med["cycle_ec_all_front"] * 1e3 < 40.0
    return out


def bench_lidar(rounds: int) -> dict:
    cal = road_lidar()
    rng = np.random.default_rng(0)
    scans = [lidar_scan(scene_lidar("nqe_curbs"), cal, rng) for _ in range(75)]
    core = LidarRoad()
    mv = motion_between(10.0, 0.0, 1 / 75)
    add, fit, base = [], [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for s in scans:
            core.add(s, cal, mv)
        add.append((time.perf_counter() - t0) / len(scans))
        t0 = time.perf_counter()
        for _k in range(10):
            core.fit()
        fit.append((time.perf_counter() - t0) / 10)
        t0 = time.perf_counter()
        for s in scans:
            np.sort(np.asarray(s.ranges))
        base.append((time.perf_counter() - t0) / len(scans))
    b = float(np.median(base))
    a, f = float(np.median(add)), float(np.median(fit))
    return {"add_scan_ms": round(a * 1e3, 3), "fit_ms": round(f * 1e3, 3), "sort_ranges_ms": round(b * 1e3, 4),
            "add_vs_sort": round(a / b, 1), "per_second_cpu_share": round(75 * a + 10 * f, 3)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    rig = manifest_rig()
    result: dict = {"threads": 1, "frame": [640, 480], "rig": [f"{n} on {c}" for n, c, _ in rig], "sets": {}}
    for name, views in frame_sets().items():
        result["sets"][name] = bench_set(views, rig, args.rounds)
    result["lidar_road"] = bench_lidar(args.rounds)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
