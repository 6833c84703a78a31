"""The detector nodes as real module processes on a real loopback Zenoh session."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from modules.detect_common.drive import scene_lidar
from modules.detect_common.synthetic import (
    GroundGrid,
    dexter_camera,
    lidar_scan,
    render,
    road_lidar,
    two_lane_road,
)
from modules.lanegeom import Fit
from tests.conftest import REPO, stop_process
from topics.bus import ENV_BUS, BusConfig
from topics.messages import CameraFrame, PhysicalState, PixelEncoding


def start(ep: str, entry: str, name: str, params: dict) -> subprocess.Popen[str]:
    env = dict(os.environ)
    env[ENV_BUS] = BusConfig(connect=[ep]).to_json()
    return subprocess.Popen([sys.executable, "-m", "topics.runtime", entry, "--name", name,
                             "--params", json.dumps(params)], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


stop = stop_process


def wait_for(pred, timeout: float, tick) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        tick()
        if pred():
            return True
        time.sleep(0.05)
    return False


def test_rake_edge_node_reports_the_ego_lines(hub, front_cal_file: Path) -> None:
    bus, ep = hub
    cal = dexter_camera().calibration("front_center")
    road = two_lane_road(offset=-1.8)
    img = render(road, GroundGrid(cal))
    frames = bus.publisher("dex/camera/front_center/frame")
    lines = bus.latest("dex/detect/rake_edge/lines", timeout=5.0)
    proc = start(ep, "modules.rake_edge.node:RakeEdgeNode", "rake_edge", {"calibration": str(front_cal_file)})
    seq = [0]

    def tick() -> None:
        seq[0] += 1
        frames.put(CameraFrame(stamp=seq[0], camera_id="front_center", encoding=PixelEncoding.BGR8,
                               width=640, height=480, sequence=seq[0], data=img))

    try:
        assert wait_for(lambda: lines.get() is not None, 20, tick), "no LineReport from the node"
        rep = lines.get()
        assert rep.source == "rake_edge" and rep.camera == "front_center" and rep.stamp >= 1
        cs = sorted(f.c for f in rep.fits)
        for true_c in (-1.8, 1.8):  # the ego lane's lines
            assert min(abs(c - true_c) for c in cs) < 0.2, cs
        assert all(f.source == "rake_edge" and 0 <= f.confidence <= 1 for f in rep.fits)
    finally:
        stop(proc)
    assert proc.returncode == 0, proc.stdout.read() if proc.stdout else ""


def test_lidar_node_finds_curbs_while_driving(hub, lidar_cal_file: Path) -> None:
    bus, ep = hub
    cal = road_lidar()
    world = scene_lidar("nqe_curbs")
    rng = np.random.default_rng(1)
    scans = bus.publisher("dex/lidar/road/scan")
    state = bus.publisher("dex/vehicle/state")
    lines = bus.latest("dex/detect/lidar_road/lines", timeout=5.0)
    proc = start(ep, "modules.lidar_road.node:LidarRoadNode", "lidar_road",
                 {"calibration": str(lidar_cal_file), "rate_hz": 20})
    stamp = [0]

    def tick() -> None:
        for _ in range(4):
            stamp[0] += 13_333_333
            state.put(PhysicalState(stamp=stamp[0], latitude=41.5, longitude=-81.6, heading=0.0, speed=5.0))
            scans.put(lidar_scan(world, cal, rng, stamp=stamp[0]))

    def curbs_seen() -> bool:
        rep = lines.get()
        return rep is not None and sum(1 for f in rep.fits if f.kind == "curb") == 2

    try:
        assert wait_for(curbs_seen, 25, tick), (lines.get(), proc.poll())
        rep = lines.get()
        for f in rep.fits:
            fit = Fit(f.a, f.b, f.c)
            target = {"left_curb": -5.4, "right_curb": 1.8, "left": -1.8}[f.position.value]
            y = np.linspace(max(f.start, 0.0), f.valid_length, 5)  # where it was measured
            assert np.abs(fit.x_at(y) - target).max() < 0.15, rep.fits
    finally:
        stop(proc)
    assert proc.returncode == 0, proc.stdout.read() if proc.stdout else ""


def test_every_camera_node_publishes_its_lines(hub, front_cal_file: Path, tmp_path: Path) -> None:
    """Edge Crawler, Color Roadbed and Texture on the front camera, Side Camera on side_right,
    all running at once: each reports on its own topic, stamped with the frame's time."""
    from modules.detect_common.synthetic import side_camera
    from modules.lanegeom import save_calibration

    bus, ep = hub
    side_cal = side_camera(left=False).calibration("side_right")
    side_file = tmp_path / "side_right.yaml"
    save_calibration(side_cal, side_file)
    road = two_lane_road(offset=-1.8, paint=(), margin=0.0)
    front_img = render(road, GroundGrid(dexter_camera().calibration("front_center")))
    side_img = render(road, GroundGrid(side_cal))
    nodes = {
        "edge_crawler": ("modules.edge_crawler.node:EdgeCrawlerNode", {"calibration": str(front_cal_file)}),
        "color_roadbed": ("modules.color_roadbed.node:ColorRoadbedNode", {"calibration": str(front_cal_file)}),
        "texture_road": ("modules.texture_road.node:TextureRoadNode", {"calibration": str(front_cal_file)}),
        "side_camera": ("modules.side_camera.node:SideCameraNode",
                        {"calibration": str(side_file), "camera": "side_right"}),
    }
    readers = {name: bus.latest(f"dex/detect/{name}/lines", timeout=5.0) for name in nodes}
    front = bus.publisher("dex/camera/front_center/frame")
    side = bus.publisher("dex/camera/side_right/frame")
    procs = [start(ep, entry, name, params) for name, (entry, params) in nodes.items()]
    seq = [0]

    def tick() -> None:
        seq[0] += 1
        for pub, img, cam in ((front, front_img, "front_center"), (side, side_img, "side_right")):
            pub.put(CameraFrame(stamp=seq[0], camera_id=cam, encoding=PixelEncoding.BGR8, width=640,
                                height=480, sequence=seq[0], data=img))

    try:
        assert wait_for(lambda: all(r.get() is not None and r.get().fits for r in readers.values()), 30, tick), \
            {n: r.get() for n, r in readers.items()}
        right = readers["side_camera"].get()
        assert right.camera == "side_right" and [f.position for f in right.fits] == ["right"]
        assert {f.position for f in readers["color_roadbed"].get().fits} <= {"left_curb", "right_curb"}
    finally:
        for proc in procs:
            stop(proc)
    assert all(proc.returncode == 0 for proc in procs)


def test_a_frame_of_another_shape_than_the_calibration_is_refused(hub, front_cal_file: Path) -> None:
    # Before, any size was stretched onto the calibration: a 3x3000 image gave two "lines".
    # A frame of the same aspect (a half-size stream) is mapped by scale, and still detects.
    bus, ep = hub
    cal = dexter_camera().calibration("front_center")
    img = render(two_lane_road(offset=-1.8), GroundGrid(cal))
    frames = bus.publisher("dex/camera/front_center/frame")
    lines = bus.latest("dex/detect/rake_edge/lines", timeout=5.0)
    status = bus.latest("dex/status/rake_edge", timeout=5.0)
    proc = start(ep, "modules.rake_edge.node:RakeEdgeNode", "rake_edge", {"calibration": str(front_cal_file)})
    tall = np.zeros((3000, 4, 3), np.uint8)
    seq = [0]

    def put(data: np.ndarray) -> None:
        seq[0] += 1
        frames.put(CameraFrame(stamp=seq[0], camera_id="front_center", encoding=PixelEncoding.BGR8,
                               width=data.shape[1], height=data.shape[0], sequence=seq[0], data=data))

    try:
        assert wait_for(lambda: (s := status.get()) is not None and "frames refused" in s.message,
                        20, lambda: put(tall)), "the node did not refuse the 4x3000 frame"
        assert "4x3000 frame does not have the shape" in status.get().message
        assert lines.get() is None  # no report for such a frame
        half = np.ascontiguousarray(img[::2, ::2])
        assert wait_for(lambda: (r := lines.get()) is not None and len(r.fits) >= 2, 20,
                        lambda: put(half)), "no lines from a half-size frame"
        assert proc.poll() is None
    finally:
        stop(proc)
