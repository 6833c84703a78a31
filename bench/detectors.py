"""Benchmark of the road detectors (thesis 6, 7): prints one JSON object.

Time per 640x480 frame of each camera detector, and of all camera detectors of one cycle of
the five-camera rig (Edge Crawler on the three front cameras; Color Roadbed and Texture on the
4.5 mm one, Rake Edge on the 6 mm one; Side Camera on both side cameras; `cycle_ec_center` is
the same with the Edge Crawler on the centre camera only), on one core
(cv2.setNumThreads(1)). Every figure is also given as a ratio to `cv2.Canny` on the same
frames, measured interleaved in the same run. Goal: one rig cycle under 40 ms. The LIDAR
detector is timed per scan against `np.sort` of the scan's ranges (a trivial per-scan cost).

Frames: synthetic DEXTER-camera renders of a painted road (clean), and the Udacity road frames
resized to 640x480 (real, noisy: hills, trees, cars).

    python bench/detectors.py [--rounds 5]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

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

UDACITY = REPO.parent / "shared" / "data" / "udacity-calibration" / "test_images"
UDACITY_CAL = REPO / "modules" / "lanegeom" / "data" / "udacity.yaml"


def frame_sets() -> dict[str, tuple[list[np.ndarray], CameraCalibration, list[np.ndarray], CameraCalibration]]:
    """Per set: front frames + calibration, side frames + calibration."""
    front = dexter_camera().calibration("front_center")
    side = side_camera(left=True).calibration("side_left")
    fg, sg = GroundGrid(front), GroundGrid(side)
    synth_f = [render(scene_road("nqe", k), fg, k) for k in range(8)]
    synth_s = [render(scene_road("plumbrook", k), sg, k) for k in range(8)]
    sets = {"synthetic": (synth_f, front, synth_s, side)}
    if UDACITY_CAL.exists() and UDACITY.is_dir():
        cal = load_calibration(UDACITY_CAL)
        real = [cv2.resize(cv2.imread(str(p)), (640, 480), interpolation=cv2.INTER_AREA)
                for p in sorted(UDACITY.glob("*.jpg"))]
        sets["udacity"] = (real, cal, synth_s, side)
    return sets


def canny(img: np.ndarray, _cal: object = None, _ctx: object = None) -> object:
    return cv2.Canny(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY), 50, 150)


def time_per_frame(fn, frames: list[np.ndarray], cal: CameraCalibration) -> float:
    t0 = time.perf_counter()
    for f in frames:
        fn(f, cal, None)
    return (time.perf_counter() - t0) / len(frames)


def bench_set(front: list[np.ndarray], fcal: CameraCalibration, side: list[np.ndarray], scal: CameraCalibration,
              rounds: int) -> dict:
    dets = {
        "edge_crawler": EdgeCrawler().detect, "rake_edge": RakeEdge().detect,
        "color_roadbed": ColorRoadbed().detect, "texture_road": TextureRoad().detect,
    }
    side_det = SideCamera(SideCameraParams(side="left")).detect
    for fn in [*dets.values(), canny]:  # warm up (ground tables, caches)
        fn(front[0], fcal, None)
    side_det(side[0], scal, None)
    samples: dict[str, list[float]] = {k: [] for k in [*dets, "side_camera", "canny", "cycle", "cycle_ec_center"]}
    for _ in range(rounds):
        # Interleaved: the baseline runs between the detectors, so load changes hit both.
        samples["canny"].append(time_per_frame(canny, front, fcal))
        for name, fn in dets.items():
            samples[name].append(time_per_frame(fn, front, fcal))
        samples["side_camera"].append(time_per_frame(side_det, side, scal))
        samples["canny"].append(time_per_frame(canny, front, fcal))
        t0 = time.perf_counter()
        for k in range(len(front)):
            img, simg = front[k], side[k % len(side)]
            for _cam in range(3):
                dets["edge_crawler"](img, fcal, None)
            for name in ("rake_edge", "color_roadbed", "texture_road"):
                dets[name](img, fcal, None)
            for _cam in range(2):
                side_det(simg, scal, None)
        samples["cycle"].append((time.perf_counter() - t0) / len(front))
        # The same rig with the Edge Crawler on the centre camera only (the thesis does not say
        # which cameras it ran on).
        t0 = time.perf_counter()
        for k in range(len(front)):
            img, simg = front[k], side[k % len(side)]
            for name in ("edge_crawler", "rake_edge", "color_roadbed", "texture_road"):
                dets[name](img, fcal, None)
            for _cam in range(2):
                side_det(simg, scal, None)
        samples["cycle_ec_center"].append((time.perf_counter() - t0) / len(front))
    med = {k: float(np.median(v)) for k, v in samples.items()}
    base = med["canny"]
    out = {k: {"ms": round(v * 1e3, 3), "vs_canny": round(v / base, 2)} for k, v in med.items() if k != "canny"}
    out["canny_ms"] = round(base * 1e3, 3)
    out["cycle_under_40ms"] = med["cycle"] * 1e3 < 40.0
    out["cycle_ec_center_under_40ms"] = med["cycle_ec_center"] * 1e3 < 40.0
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
    result = {"threads": 1, "frame": [640, 480], "sets": {}}
    for name, (front, fcal, side, scal) in frame_sets().items():
        result["sets"][name] = bench_set(front, fcal, side, scal, args.rounds)
    result["lidar_road"] = bench_lidar(args.rounds)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
