"""A picture of the rig's view at one point of the route: the three forward cameras on top,
the two side cameras and a bird's-eye view of the LIDAR hits below (for docs and tuning)."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from hal.sim.camera_backend import sensor_seed
from hal.sim.ground_cache import load_ground
from hal.sim.lidar import LidarSim
from hal.sim.pedestrians import place_pedestrians
from hal.sim.raised import raised_quads
from hal.sim.render import CameraRenderer
from hal.sim.rig import cameras, lidar_calibration
from hal.sim.world import World

ORDER = ("front_left", "front_center", "front_right", "side_left", "side_right")


def render_preview(world: World, at: float, only: str | None = None) -> NDArray[np.uint8]:
    sc = world.scenario
    ground = load_ground(world)
    rigs = cameras(sc)
    p = world.route.curve.at(at)
    h = world.route.curve.heading_at(at)
    if only is not None:
        if only not in rigs:
            raise KeyError(f"unknown camera {only!r}; known: {', '.join(rigs)}")
        return CameraRenderer(rigs[only], ground, sc.lighting, sensor_seed(sc.seeds.sensors, only),
                              pedestrians=place_pedestrians(world), raised=raised_quads(world)).render(p[0], p[1], h, 0)[0]
    people, raised = place_pedestrians(world), raised_quads(world)
    tiles = []
    for cam_id in ORDER:
        img = CameraRenderer(rigs[cam_id], ground, sc.lighting, sensor_seed(sc.seeds.sensors, cam_id),
                             pedestrians=people, raised=raised).render(p[0], p[1], h, 0)[0]
        cv2.putText(img, cam_id, (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 255, 255), 2, cv2.LINE_AA)
        tiles.append(img)
    tiles.append(_lidar_view(world, ground, p, h))
    return cv2.resize(np.vstack([np.hstack(tiles[:3]), np.hstack(tiles[3:])]), None, fx=0.5, fy=0.5,
                      interpolation=cv2.INTER_AREA)


def _lidar_view(world: World, ground, p: NDArray[np.float64], h: float) -> NDArray[np.uint8]:
    """Top view, 20 m square ahead of the car: ground colour, LIDAR hits coloured by reflectivity."""
    sim = LidarSim(world, ground, lidar_calibration(world.scenario), world.scenario.seeds.sensors)
    _, refl = sim.scan(p[0], p[1], h, 0)
    ranges, pts, _ = sim.scan_clean(p[0], p[1], h)
    size, span = 480, 20.0
    jj, ii = np.mgrid[0:size, 0:640]
    x = (ii - 320) * span / size
    y = (size - jj) * span / size
    hr = np.radians(h)
    e = p[0] + x * np.cos(hr) + y * np.sin(hr)
    n = p[1] - x * np.sin(hr) + y * np.cos(hr)
    img = ground.color_at(np.column_stack([e.ravel(), n.ravel()])).reshape(size, 640, 3).copy()
    for k in np.flatnonzero(np.isfinite(ranges)):
        d = pts[k, :2] - p
        lx = d[0] * np.cos(hr) - d[1] * np.sin(hr)
        ly = d[0] * np.sin(hr) + d[1] * np.cos(hr)
        c = (int(320 + lx * size / span), int(size - ly * size / span))
        v = int(refl[k])
        cv2.circle(img, c, 3, (0, v, 255 - v), -1)
    cv2.putText(img, "lidar (top view, 20 m)", (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 255, 255), 2, cv2.LINE_AA)
    return img
