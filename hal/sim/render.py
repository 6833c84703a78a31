"""Camera frames from the world (thesis 4.2): each pixel is mapped to the ground plane through
the camera's calibration and the vehicle's true pose, and the ground raster is sampled there,
all in one cv2.warpPerspective (image -> vehicle ground -> world -> raster is one homography).
Above the horizon (and beyond `max_range`) is sky. Then auto-exposure (a bright sky in view
darkens the road, as the DFK 21AF04 did) and sensor noise.

Deterministic: frame k of a camera depends only on the scenario, the pose and k.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray

from hal.sim.ground import GroundRaster
from hal.sim.pedestrians import Pedestrian, draw_pedestrians
from hal.sim.raised import Raised, draw_raised
from hal.sim.rig import CameraRig, pinhole
from hal.sim.scenario import Lighting
from modules.lanegeom import CameraCalibration

MAX_RANGE = 150.0  # m of ground drawn before the sky
AE_TARGET = 105.0  # mean grey level the auto-exposure aims at
NOISE_SIGMA = 3.0  # grey levels of sensor noise
NOISE_MEAN = 8  # noise is stored as uint8 around this mean
BASE_EXPOSURE_US = 4000.0
SKY_STEP_DEG = 5.0


def vehicle_to_world(east: float, north: float, heading_deg: float) -> NDArray[np.float64]:
    """3x3: [e, n, 1] = V @ [x right, y forward, 1] for a vehicle at a pose (Appendix C)."""
    h = np.radians(heading_deg)
    c, s = np.cos(h), np.sin(h)
    return np.array([[c, s, east], [-s, c, north], [0.0, 0.0, 1.0]])


@dataclass
class CameraRenderer:
    """Renders one camera of the rig from a ground raster."""

    rig: CameraRig
    ground: GroundRaster
    lighting: Lighting
    seed: int
    auto_exposure: bool = True
    noise: bool = True
    pedestrians: list[Pedestrian] = field(default_factory=list)
    raised: Raised | None = None  # curbs and barriers (hal.sim.raised), drawn over the ground
    calibration: CameraCalibration = field(init=False)
    _gain: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        cam = pinhole(self.rig)
        self.camera = cam
        self.calibration = cam.calibration(f"sim_{self.rig.camera_id}")
        self.size = cam.size
        w, h = self.size
        jj, ii = np.mgrid[0:h, 0:w]
        ij = np.column_stack([ii.ravel(), jj.ravel()]).astype(float)
        xy = self.calibration.image_to_ground(ij, undistorted=True)
        dist = np.hypot(xy[:, 0] - self.rig.mount.x, xy[:, 1] - self.rig.mount.y)
        sky = ~np.isfinite(dist) | (dist > MAX_RANGE)
        self.sky_mask = sky.reshape(h, w).astype(np.uint8)
        self._sky_base(cam)
        rng = np.random.default_rng(self.seed)
        noise = rng.normal(NOISE_MEAN, NOISE_SIGMA, (h + 32, w + 32, 3))
        self._noise = np.clip(noise, 0, 255).astype(np.uint8)
        self._to_cells = self.ground.geometry.world_to_cell()

    def _sky_base(self, cam) -> None:
        """The sky without the sun: brighter towards the horizon, slightly blue; and the
        viewing ray of every pixel (vehicle axes) for the sun's glow."""
        w, h = self.size
        rot, _ = cam.world_to_camera()
        k_inv = np.linalg.inv(cam.intrinsics.matrix)
        jj, ii = np.mgrid[0:h, 0:w]
        rays = np.stack([ii, jj, np.ones_like(ii)], axis=-1).reshape(-1, 3) @ k_inv.T @ rot
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        base = self.lighting.sky * (1.0 - 0.25 * np.clip(rays[:, 2], 0.0, 1.0))
        self._sky_plain = np.stack([base, base * 0.93, base * 0.82], axis=-1).astype(np.float32)
        self._rays = rays.astype(np.float32)
        self._sky_cache: dict[int, NDArray[np.uint8]] = {}

    def sky_for(self, heading: float) -> NDArray[np.uint8]:
        """The sky seen with the car heading `heading` deg: the sun's glow where the sun is
        (cached per 5 deg of heading)."""
        key = int(round(heading / SKY_STEP_DEG)) % int(360 / SKY_STEP_DEG)
        sky = self._sky_cache.get(key)
        if sky is None:
            if len(self._sky_cache) > 24:
                self._sky_cache.clear()
            az = np.radians(self.lighting.sun_azimuth - key * SKY_STEP_DEG)  # relative to the car
            el = np.radians(self.lighting.sun_elevation)
            sun = np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)], np.float32)
            w, h = self.size
            plain = self._sky_cache.get(-1)
            if plain is None:
                plain = np.clip(self._sky_plain, 0, 255).astype(np.uint8).reshape(h, w, 3)
                self._sky_cache[-1] = plain
            near = np.flatnonzero(self._rays @ sun > 0.88)  # within ~28 deg of the sun
            if len(near) == 0:
                sky = plain
            else:
                glow = (self._rays[near] @ sun) ** 40 * 70.0
                flat = plain.reshape(-1, 3).copy()
                flat[near] = np.clip(self._sky_plain[near] + glow[:, None], 0, 255).astype(np.uint8)
                sky = flat.reshape(h, w, 3)
            self._sky_cache[key] = sky
        return sky

    def homography(self, east: float, north: float, heading: float) -> NDArray[np.float64]:
        """Image pixel -> raster cell, for the vehicle at a pose."""
        return self._to_cells @ vehicle_to_world(east, north, heading) @ self.calibration.ground_from_image

    def render_clean(self, east: float, north: float, heading: float) -> NDArray[np.uint8]:
        """The ground and sky without exposure or noise (geometry tests use this)."""
        w, h = self.size
        m = self.homography(east, north, heading)
        img = cv2.warpPerspective(self.ground.bgr, m, (w, h), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                  borderMode=cv2.BORDER_CONSTANT, borderValue=self.ground.far_color)
        cv2.copyTo(self.sky_for(heading), self.sky_mask, img)
        if self.raised is not None or self.pedestrians:
            to_vehicle = np.linalg.inv(vehicle_to_world(east, north, heading))
            if self.raised is not None:
                draw_raised(img, self.raised, self.camera.project, to_vehicle,
                            np.array([self.rig.mount.x, self.rig.mount.y]))
            if self.pedestrians:
                draw_pedestrians(img, self.pedestrians, self.camera.project, to_vehicle)
        return img

    def render(self, east: float, north: float, heading: float, index: int) -> tuple[NDArray[np.uint8], float]:
        """Frame `index` at a pose: (BGR image, exposure in microseconds)."""
        img = self.render_clean(east, north, heading)
        gain = 1.0
        if self.auto_exposure:
            mean = float(np.mean(cv2.mean(img)[:3]))
            want = float(np.clip(AE_TARGET / max(mean, 1.0), 0.35, 3.0))
            # The camera's exposure loop settles over a few frames.
            self._gain = want if self._gain is None else self._gain + 0.5 * (want - self._gain)
            gain = self._gain
        if not self.noise:
            return (cv2.convertScaleAbs(img, alpha=gain) if gain != 1.0 else img), BASE_EXPOSURE_US * gain
        r = np.random.default_rng((self.seed, index))
        dy, dx = (int(v) for v in r.integers(0, 32, 2))
        w, h = self.size
        out = cv2.convertScaleAbs(img, alpha=gain, beta=-NOISE_MEAN)
        cv2.add(out, self._noise[dy:dy + h, dx:dx + w], dst=out)
        return out, BASE_EXPOSURE_US * gain
