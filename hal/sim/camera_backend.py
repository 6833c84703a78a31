"""`sim:CAMERA?scenario=FILE`: a camera of the simulated rig as a hal.camera backend, so the
camera node publishes simulated frames exactly as it publishes real ones (thesis 4.2).

    sim:front_center?scenario=scenarios/nqe.yaml                 pose from dex/truth/pose (bus)
    sim:side_left?scenario=scenarios/quad.yaml&pose=lockstep     pose from a lockstep run
    parameters: fps=15, pose=bus|lockstep, follow=map|truth (lockstep), pace=1|0,
                format=bgr|yuyv, noise=1|0

Without `scenario=` the scenario comes from $DEXTER_SIM_SCENARIO (so base.yaml's plain
`sim:front_left` specs work). `pose=bus` reads the true pose the simulated vehicle controller publishes; `pose=lockstep`
drives the scenario's own deterministic run (hal.sim.runner) and renders frame k at time k/fps,
so every camera of a scenario sees the same drive without a bus. `pace=0` renders as fast as
asked (offline); frame stamps are then simulated time.
"""

from __future__ import annotations

import os
import threading
import time
import zlib

import numpy as np

from hal.camera.base import CameraInfo
from hal.camera.convert import from_bgr
from hal.camera.errors import CameraDisconnected, CameraNotFound, EndOfStream
from hal.camera.frame import Frame
from hal.camera.registry import register_backend
from hal.camera.spec import CameraSpec, Param, choice, flag, positive_float
from hal.sim.rig import cameras
from hal.vehicle.convert import wrap_heading
from topics.messages import PixelEncoding

PARAMS = {
    "scenario": Param(str, None, None, "a scenario YAML path"),
    "fps": positive_float(15.0),
    "pose": choice(("bus", "lockstep"), "bus"),
    "follow": choice(("map", "truth"), "map"),
    "pace": flag(True),
    "format": choice(("bgr", "yuyv"), "bgr"),
    "noise": flag(True),
}
POSE_TOPIC = "dex/truth/pose"
SCENARIO_ENV = "DEXTER_SIM_SCENARIO"  # the scenario of specs without scenario= (base.yaml's)
_BUS_LOCK = threading.Lock()
_BUS: list[object] = []  # one Zenoh session per process, shared by its sim cameras


def sensor_seed(seed: int, camera_id: str) -> int:
    """A camera's noise seed: stable across processes (str hashes are not)."""
    return zlib.crc32(f"{seed}:{camera_id}".encode())


def _bus():
    from topics.bus import Bus, BusConfig

    with _BUS_LOCK:
        if not _BUS:
            _BUS.append(Bus(BusConfig.from_env()))
        return _BUS[0]


class SimCamera:
    """One simulated camera: renders the world from the true pose, paced at `fps`."""

    def __init__(self, spec: CameraSpec) -> None:
        from hal.sim.ground_cache import load_ground
        from hal.sim.pedestrians import place_pedestrians
        from hal.sim.raised import raised_quads
        from hal.sim.render import CameraRenderer
        from hal.sim.scenario import load_scenario
        from hal.sim.world import World
        from hal.sim.yaml_lines import ScenarioError

        self.spec = spec
        opts = spec.take(PARAMS)
        opts["scenario"] = opts["scenario"] or os.environ.get(SCENARIO_ENV, "")
        if not opts["scenario"]:
            raise spec.error("scenario=", f"missing: sim:CAMERA?scenario=scenarios/nqe.yaml (or set ${SCENARIO_ENV})")
        try:
            world = World(load_scenario(opts["scenario"]))
        except (ScenarioError, ValueError) as exc:
            raise spec.error(f"scenario={opts['scenario']}", str(exc)) from None
        rigs = cameras(world.scenario)
        if spec.target not in rigs:
            raise CameraNotFound(f"camera {spec.text}: no simulated camera {spec.target!r}; "
                                 f"known: {', '.join(rigs)}")
        self.world, self.opts = world, opts
        self.renderer = CameraRenderer(rigs[spec.target], load_ground(world), world.scenario.lighting,
                                       sensor_seed(world.scenario.seeds.sensors, spec.target),
                                       noise=opts["noise"], pedestrians=place_pedestrians(world),
                                       raised=raised_quads(world))
        self.encoding = PixelEncoding.BGR8 if opts["format"] == "bgr" else PixelEncoding.YUYV
        self.info = CameraInfo(640, 480, opts["fps"], self.encoding,
                               f"simulated {spec.target} in {world.scenario.name}")
        self.dropped = 0
        self._k = 0
        self._t0 = time.monotonic()
        self._poses = None
        self._reader = None
        if opts["pose"] == "lockstep":
            from hal.sim.runner import run_lockstep

            self._poses = run_lockstep(world, opts["follow"]).poses
        else:
            self._reader = _bus().latest(POSE_TOPIC, timeout=1.0)

    def _pose(self, t: float, timeout_s: float):
        if self._poses is not None:
            return self._lockstep_pose(t)
        deadline = time.monotonic() + timeout_s
        while True:
            pose = self._reader.get()  # type: ignore[union-attr]
            if pose is not None:
                return pose
            if time.monotonic() > deadline:
                raise CameraDisconnected(f"camera {self.spec.text}: no true pose on {POSE_TOPIC}")
            time.sleep(0.01)

    def _lockstep_pose(self, t: float):
        """The lockstep run's pose at `t`, interpolated between its 10 Hz samples."""
        from hal.sim.runner import CRUMB_HZ

        poses = self._poses
        f = t * CRUMB_HZ
        i = int(np.floor(f))
        if i + 1 >= len(poses):  # type: ignore[arg-type]
            raise EndOfStream(f"camera {self.spec.text}: the scenario's run ended")
        a, b, u = poses[i], poses[i + 1], f - i  # type: ignore[index]
        dh = (b.heading - a.heading + 180.0) % 360.0 - 180.0
        return a.model_copy(update={
            "latitude": a.latitude + u * (b.latitude - a.latitude),
            "longitude": a.longitude + u * (b.longitude - a.longitude),
            "heading": wrap_heading(a.heading + u * dh),
            "stamp": a.stamp + int(u * (b.stamp - a.stamp)),
        })

    def read(self, timeout_s: float = 1.0) -> Frame:
        period = 1.0 / self.opts["fps"]
        t = self._k * period
        if self.opts["pace"]:
            delay = self._t0 + t - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            elif delay < -period:  # fell behind: skip to now, count what was skipped
                skipped = int(-delay / period)
                self.dropped += skipped
                self._k += skipped
                t = self._k * period
        pose = self._pose(t, timeout_s)
        en = self.world.frame.to_en(pose.latitude, pose.longitude).reshape(2)
        img, exposure = self.renderer.render(float(en[0]), float(en[1]), pose.heading, self._k)
        stamp = time.time_ns() if self.opts["pace"] else int(pose.stamp)
        data = img if self.encoding is PixelEncoding.BGR8 else from_bgr(img, self.encoding)
        frame = Frame(np.ascontiguousarray(data), self.encoding, stamp, self._k, exposure)
        self._k += 1
        return frame

    def close(self) -> None:
        if self._reader is not None:
            self._reader.close()
            self._reader = None


register_backend("sim", SimCamera)
