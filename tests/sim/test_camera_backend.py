"""The `sim:` camera backend: opened by spec like any camera, frames from a lockstep run or
from the true pose on a real Zenoh bus (another process), identical to a direct render."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import cv2
import numpy as np
import pytest

from hal.camera import SpecError, open_camera
from hal.camera.errors import CameraNotFound
from hal.sim.camera_backend import sensor_seed
from hal.sim.ground_cache import load_ground
from hal.sim.pedestrians import place_pedestrians
from hal.sim.raised import raised_quads
from hal.sim.render import CameraRenderer
from hal.sim.rig import cameras
from hal.sim.scenario import load_scenario
from hal.sim.world import World
from tests.conftest import REPO, free_port
from topics.bus import Bus, BusConfig
from topics.messages import TruePose


def _scenario(tmp: Path) -> Path:
    from tests.sim.worlds import straight_rndf

    straight_rndf(tmp / "straight.rndf")
    p = tmp / "s.yaml"
    p.write_text("name: s\nrndf: straight.rndf\npreset: nqe\nroute: {lanes: ['1.1']}\nlane_width: 3.6\n"
                 "duration: 5\nground: {resolution: 0.05, margin: 10}\n")
    return p


def test_lockstep_frames_and_spec_errors(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DEXTER_SIM_CACHE", str(tmp_path / "cache"))
    scen = _scenario(tmp_path)
    cam = open_camera(f"sim:side_left?scenario={scen}&pose=lockstep&pace=0&format=yuyv")
    frames = [cam.read() for _ in range(5)]
    cam.close()
    assert [f.sequence for f in frames] == list(range(5))
    assert frames[0].data.shape == (480, 640, 2) and frames[0].encoding.value == "yuyv"
    assert frames[1].stamp_ns - frames[0].stamp_ns == pytest.approx(1e9 / 15, abs=1e3)
    with pytest.raises(CameraNotFound, match="known: front_left"):
        open_camera(f"sim:rear?scenario={scen}")
    monkeypatch.delenv("DEXTER_SIM_SCENARIO", raising=False)
    with pytest.raises(SpecError, match="scenario="):
        open_camera("sim:front_center")
    monkeypatch.setenv("DEXTER_SIM_SCENARIO", str(scen))
    env_cam = open_camera("sim:front_center?pose=lockstep&pace=0")
    assert env_cam.read().data.shape == (480, 640, 3)
    env_cam.close()
    with pytest.raises(SpecError, match="pose="):
        open_camera(f"sim:front_center?scenario={scen}&pose=gps")


def test_frame_from_the_bus_pose_in_another_process(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    scen = _scenario(tmp_path)
    os.environ["DEXTER_SIM_CACHE"] = str(cache)
    try:
        world = World(load_scenario(scen))
        ground = load_ground(world)
    finally:
        del os.environ["DEXTER_SIM_CACHE"]
    e, n, h = world.start_pose()
    lat, lon = world.to_latlon(np.array([[e, n + 20.0]]))
    pose = TruePose(stamp=1, x=e, y=n + 20.0, heading=h, latitude=float(lat[0]), longitude=float(lon[0]))
    ep = f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(listen=[ep]))
    stop = threading.Event()

    def publish() -> None:
        pub = bus.publisher("dex/truth/pose")
        while not stop.wait(0.05):
            pub.put(pose)

    th = threading.Thread(target=publish, daemon=True)
    th.start()
    out = tmp_path / "frame.png"
    env = {**os.environ, "DEXTER_SIM_CACHE": str(cache),
           "DEX_BUS": BusConfig(listen=["tcp/127.0.0.1:0"], connect=[ep]).to_json()}
    try:
        r = subprocess.run([sys.executable, "-m", "dexlaunch", "camera", "grab",
                            f"sim:front_center?scenario={scen}&pose=bus&noise=0", "-o", str(out), "--timeout", "20"],
                           capture_output=True, text=True, timeout=60, cwd=REPO, env=env)
    finally:
        stop.set()
        th.join(timeout=5)
        bus.close()
    assert r.returncode == 0, r.stderr
    got = cv2.imread(str(out))
    sc = world.scenario
    rig = cameras(sc)["front_center"]
    # Without sensor noise every frame at one pose is the same, whichever index the grab got.
    want, _ = CameraRenderer(rig, ground, sc.lighting, sensor_seed(sc.seeds.sensors, "front_center"),
                             noise=False, pedestrians=place_pedestrians(world), raised=raised_quads(world)).render(
        *world.frame.to_en(pose.latitude, pose.longitude).reshape(2), pose.heading, 0)
    assert np.array_equal(got, want)


def test_noisy_lockstep_frames_are_the_same_in_every_process(tmp_path: Path) -> None:
    scen = _scenario(tmp_path)
    env = {**os.environ, "DEXTER_SIM_CACHE": str(tmp_path / "cache")}
    shots = []
    for k in range(2):
        out = tmp_path / f"f{k}.png"
        r = subprocess.run([sys.executable, "-m", "dexlaunch", "camera", "grab",
                            f"sim:side_right?scenario={scen}&pose=lockstep&pace=0", "-o", str(out), "--skip", "3"],
                           capture_output=True, text=True, timeout=60, cwd=REPO, env=env)
        assert r.returncode == 0, r.stderr
        shots.append(cv2.imread(str(out)))
    assert np.array_equal(shots[0], shots[1])
    assert shots[0].std() > 5  # a real picture, with its noise
