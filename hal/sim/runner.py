"""The lockstep offline run (issue 8): the vehicle-controller core (hal.sim.vehicle_controller)
driven by breadcrumbs from the a priori map (or the true road), with the scenario's GPS error,
on simulated time. The fast path for tests and for `dexlaunch sim run`.

The breadcrumbs are made in the frame the car believes (the GPS fix); the controller steers
with the same GPS, so in truth it follows the trail shifted by the GPS error
(`ControllerConfig.steer_on_gps`, as the live controller does).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from hal.sim.gps import ControllerGps, GpsModel
from hal.sim.map_path import MapPath
from hal.sim.vehicle_controller import ControllerCore, start_state
from hal.sim.world import World
from hal.vehicle.convert import wrap_heading
from hal.vehicle.protocol import WireBreadcrumbs
from topics.messages import PhysicalState, TruePose

CRUMB_HZ = 10.0
T0_NS = 1_000_000_000_000_000_000  # a fixed epoch so runs are byte-identical


@dataclass
class RunResult:
    poses: list[TruePose] = field(default_factory=list)
    states: list[PhysicalState] = field(default_factory=list)


def run_lockstep(world: World, follow: str = "map", duration: float | None = None,
                 progress: Callable[[float, float], None] | None = None) -> RunResult:
    """Drive the route for the scenario's duration; `follow` is `map` or `truth`. `progress` is
    called with (simulated s, total s) at every step (an hour takes minutes on a loaded machine)."""
    if follow not in ("map", "truth"):
        raise ValueError(f"follow must be 'map' or 'truth', got {follow!r}")
    sc = world.scenario
    e, n, h = world.start_pose()
    lat, lon = world.to_latlon(np.array([[e, n]]))
    core_ref: list[ControllerCore] = []
    gps = ControllerGps(GpsModel(sc.gps, sc.seeds.gps), lambda: np.array([core_ref[0].state.x, core_ref[0].state.y]))
    core = ControllerCore(world.frame, start_state(world.frame, float(lat[0]), float(lon[0]), h, sc.speed), gps)  # type: ignore[arg-type]
    core_ref.append(core)
    path = MapPath(world.map_route if follow == "map" else world.route, sc.speed, s0=sc.start.s)
    out = RunResult()
    steps = int(round((duration or sc.duration) * CRUMB_HZ))
    for k in range(steps + 1):
        t = k / CRUMB_HZ
        if progress is not None:
            progress(t, steps / CRUMB_HZ)
        stamp = T0_NS + int(round(t * 1e9))
        state = core.physical_state(stamp)
        believed = world.frame.to_en(state.latitude, state.longitude).reshape(2)
        out.poses.append(_true_pose(world, core, stamp))
        out.states.append(PhysicalState(stamp=stamp, source="sim_vehicle", latitude=state.latitude,
                                        longitude=state.longitude, heading=state.heading, speed=state.speed,
                                        yaw_rate=state.yaw_rate, steering=state.steering, gps_ok=state.gps_ok))
        if k == steps:
            break
        pts, speed, width = path.crumbs(believed)
        la, lo = world.frame.to_latlon(pts[:, 0], pts[:, 1])
        core.on_breadcrumbs(WireBreadcrumbs(stamp=stamp, latitude=la, longitude=lo, speed_limit=speed,
                                            lane_width=width, path_id=k), t)
        core.advance(t + 1.0 / CRUMB_HZ)
    return out


def _true_pose(world: World, core: ControllerCore, stamp: int) -> TruePose:
    s = core.state
    lat, lon = core.true_latlon()
    return TruePose(stamp=stamp, source="sim_vehicle", x=s.x, y=s.y, heading=wrap_heading(math.degrees(s.heading)),
                    latitude=lat, longitude=lon, speed=s.speed, yaw_rate=math.degrees(s.yaw_rate))
