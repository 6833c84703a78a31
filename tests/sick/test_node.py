"""hal.sick.node:SickNode as a real process on a real Zenoh bus, reading the emulator's pty."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from hal.sick.emulator.runner import Emulator
from modules.lanegeom.calibration_io import save_calibration
from modules.lanegeom.lidar import LidarCalibration
from modules.lanegeom.rotation import Mount
from tests.conftest import REPO, free_port
from topics.bus import ENV_BUS, Bus, BusConfig
from topics.bus.subscriber import declare_decoding
from topics.messages import LidarScan, ModuleStatus, RangeFlag

TOPIC = "dex/lidar/road/scan"


def test_node_publishes_scans_with_the_calibration_id(tmp_path: Path) -> None:
    cal = tmp_path / "lidar_road.yaml"
    save_calibration(LidarCalibration("lidar_road_test", Mount(y=1.5, z=1.9, pitch=-15.2)), cal)
    ep = f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(listen=[ep]))
    got: list[LidarScan] = []
    lock = threading.Lock()

    def on_scan(_key: str, msg: LidarScan) -> None:
        with lock:
            got.append(msg)

    sub = declare_decoding(bus.session, TOPIC, LidarScan, on_scan)
    statuses: list[str] = []
    status_sub = declare_decoding(bus.session, "dex/status/lidar_road", ModuleStatus,
                                  lambda _k, m: statuses.append(m.message))
    env = dict(os.environ, **{ENV_BUS: BusConfig(connect=[ep]).to_json()})
    params = {"port": str(tmp_path / "lms"), "baud": 500000, "calibration": str(cal)}
    with Emulator(tmp_path / "lms") as emu:
        proc = subprocess.Popen(
            [sys.executable, "-m", "topics.runtime", "hal.sick.node:SickNode", "--name",
             "lidar_road", "--params", json.dumps(params)],
            cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            deadline = time.monotonic() + 20
            while time.monotonic() < deadline and (len(got) < 30 or not statuses):
                time.sleep(0.05)
        finally:
            proc.send_signal(signal.SIGTERM)
            try:
                rc = proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                rc = proc.wait(timeout=5)
        out = proc.stdout.read() if proc.stdout else ""
        mode_after = emu.device.operating_mode
    sub.undeclare()
    status_sub.undeclare()
    bus.close()
    assert len(got) >= 30, f"only {len(got)} scans on {TOPIC}; node said:\n{out[-2000:]}"
    assert rc == 0, out[-2000:]
    assert mode_after == 0x25  # the node stopped the stream (20h 25h) on exit
    # Every way a scan is lost is in the status: damaged (crc), cut short, impossible layout.
    assert any(all(f" {w} " in m for w in ("crc", "truncated", "bad", "resyncs")) for m in statuses), statuses
    scan = got[-1]
    assert scan.calibration_id == "lidar_road_test" and scan.lidar_id == "road"
    assert len(scan.ranges) == len(scan.flags) == len(scan.reflectivity) == 181
    valid = scan.flags == RangeFlag.VALID
    assert valid.all() and np.all((scan.ranges > 6.0) & (scan.ranges < 11.0))
    indices = [m.scan_index for m in got]
    assert all((b - a) & 0xFF == 1 for a, b in zip(indices[-20:], indices[-19:], strict=False))
