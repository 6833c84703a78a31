"""DEXTER's road-detection sensors (thesis 4.2, 4.3, Figure 3): three forward cameras with 4.5,
6 and 8 mm lenses in a row on the front bar, two side cameras with 2 mm lenses on the roof
aimed down, out and slightly forward; 640x480 on a 1/4" CCD (3.6 x 2.7 mm). One SICK
LMS291-S14 at the front, pitched to meet the ground about 7 m ahead.

Mounts are in the vehicle frame (x right, y forward, z up, m; Appendix C) about the IMU.
A scenario's `cameras:` / `lidar:` entries override any of these values.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from hal.sim.scenario import MountSpec, Scenario
from modules.lanegeom import (
    CameraCalibration,
    Intrinsics,
    LidarCalibration,
    Mount,
    PinholeCamera,
    pitch_to_meet_ground,
)

SENSOR_MM = (3.6, 2.7)
SIZE = (640, 480)


@dataclass(frozen=True)
class CameraRig:
    camera_id: str
    lens_mm: float
    mount: Mount


DEFAULT_CAMERAS: dict[str, CameraRig] = {
    "front_left": CameraRig("front_left", 4.5, Mount(x=-0.35, y=1.6, z=1.55, pitch=-5.0, yaw=-2.0)),
    "front_center": CameraRig("front_center", 6.0, Mount(x=0.0, y=1.6, z=1.55, pitch=-6.0)),
    "front_right": CameraRig("front_right", 8.0, Mount(x=0.35, y=1.6, z=1.55, pitch=-5.5, yaw=2.0)),
    "side_left": CameraRig("side_left", 2.0, Mount(x=-0.8, y=0.6, z=2.0, pitch=-40.0, yaw=-70.0)),
    "side_right": CameraRig("side_right", 2.0, Mount(x=0.8, y=0.6, z=2.0, pitch=-40.0, yaw=70.0)),
}
LIDAR_HEIGHT = 0.9
LIDAR_FORWARD = 2.0
LIDAR_MEET = 7.0


def _override(mount: Mount, spec: MountSpec) -> Mount:
    changes = {k: v for k, v in spec.model_dump().items() if v is not None}
    return replace(mount, **changes)


def cameras(scenario: Scenario) -> dict[str, CameraRig]:
    """The five cameras with the scenario's overrides applied."""
    out = dict(DEFAULT_CAMERAS)
    for cam_id, spec in scenario.cameras.items():
        if cam_id not in out:
            raise KeyError(f"unknown camera {cam_id!r}; known: {', '.join(DEFAULT_CAMERAS)}")
        base = out[cam_id]
        out[cam_id] = CameraRig(cam_id, spec.lens_mm or base.lens_mm, _override(base.mount, spec.mount))
    return out


def pinhole(rig: CameraRig) -> PinholeCamera:
    return PinholeCamera(Intrinsics.from_lens(rig.lens_mm, SENSOR_MM, SIZE), rig.mount, SIZE)


def lidar_calibration(scenario: Scenario) -> LidarCalibration:
    meet = scenario.lidar.meet_ground or LIDAR_MEET
    base = Mount(x=0.0, y=LIDAR_FORWARD, z=LIDAR_HEIGHT, pitch=pitch_to_meet_ground(LIDAR_HEIGHT, meet))
    spec = scenario.lidar.mount
    mount = _override(base, spec)
    if spec.pitch is None and spec.z is not None:
        mount = replace(mount, pitch=pitch_to_meet_ground(mount.z, meet))
    return LidarCalibration("sim_lidar_road", mount)


def rig_calibrations(scenario: Scenario) -> dict[str, CameraCalibration | LidarCalibration]:
    """The calibration of every simulated sensor, by file stem: the five cameras (ids
    `sim_<camera>`, as the sim camera nodes stamp their frames) and `lidar_road`. The detector
    nodes read these as YAML files (modules never import hal), written by
    `dexlaunch sim calibrations`."""
    out: dict[str, CameraCalibration | LidarCalibration] = {
        cam_id: pinhole(rig).calibration(f"sim_{cam_id}") for cam_id, rig in cameras(scenario).items()}
    out["lidar_road"] = lidar_calibration(scenario)
    return out
