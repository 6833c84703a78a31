"""VehicleBridge and SimVehicleController as real module processes on a real bus: breadcrumbs
published on the bus drive the simulated vehicle over UDP, its state comes back on the bus."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np

from tests.conftest import REPO, free_port
from tests.vehicle.paths import FRAME, ORIGIN, curve_xy, distance_to_curve
from topics.bus import ENV_BUS, BusConfig
from topics.messages import Breadcrumbs

LEAD = 10.0


def _module(ep: str, entry: str, name: str, params: dict) -> subprocess.Popen[str]:
    env = {**os.environ, ENV_BUS: BusConfig(connect=[ep]).to_json()}
    return subprocess.Popen([sys.executable, "-m", "topics.runtime", entry, "--name", name,
                             "--params", json.dumps(params)], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _wait(pred, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.02)
    return pred()


def test_breadcrumbs_on_the_bus_drive_the_simulated_vehicle(hub) -> None:
    bus, ep = hub
    bridge_port, ctl_port = free_port(), free_port()
    lat0, lon0 = FRAME.to_latlon(0.0, -LEAD)
    procs = [
        _module(ep, "hal.vehicle.bridge:VehicleBridge", "vehicle_bridge",
                {"listen": f"127.0.0.1:{bridge_port}", "controller": f"127.0.0.1:{ctl_port}"}),
        _module(ep, "hal.sim.vehicle_controller:SimVehicleController", "sim_vehicle",
                {"listen": f"127.0.0.1:{ctl_port}", "send_to": f"127.0.0.1:{bridge_port}",
                 "origin": list(ORIGIN), "start": [float(lat0), float(lon0), 0.0]}),
    ]
    states = bus.subscriber("dex/vehicle/state", maxlen=1000)
    truth = bus.latest("dex/truth/pose", timeout=1.0)
    bridge_status = bus.latest("dex/status/vehicle_bridge", timeout=5.0)
    pub = bus.publisher("dex/vehicle/breadcrumbs")
    xy = curve_xy(lead=LEAD)
    lat, lon = FRAME.to_latlon(xy[:, 0], xy[:, 1])
    trail = Breadcrumbs(stamp=1, source="test", sequence=1, latitude=lat, longitude=lon,
                        speed_limit=np.full(len(xy), 5.0), lane_width=3.6, segment_id=1, lane_id=1)
    try:
        assert _wait(lambda: truth.get() is not None and bridge_status.get() is not None, 20), \
            "the modules did not come up"
        end = time.monotonic() + 5.0  # from rest: 2.5 s to reach 5 m/s, then 2.5 s at speed
        while time.monotonic() < end:  # the VBIL's 10 Hz
            pub.put(trail.model_copy(update={"stamp": time.time_ns()}))
            time.sleep(0.1)
        got = []
        while (m := states.try_next()) is not None:
            got.append(m)
        assert len(got) > 100  # 50 Hz through the bridge (a loaded machine may skip some)
        en = FRAME.to_en([m.latitude for m in got], [m.longitude for m in got])
        assert en[:, 1].max() > 2.0  # it drove the 10 m lead-in and onto the curve
        assert max(distance_to_curve(x, y, lead=LEAD) for x, y in en) < 0.10
        pose = truth.get()
        assert pose is not None and pose.source == "sim_vehicle" and pose.speed > 4.0
        assert abs(pose.lateral_error) < 0.10
        assert _wait(lambda: "sent" in bridge_status.get().message, 3)
        status = bridge_status.get().message
        assert "dropped: none" in status, status
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)
