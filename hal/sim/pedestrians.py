"""Pedestrians (thesis 10.1: the Case quad's "preponderance of fearless pedestrians"): people
standing beside and on the road at seeded places along the route, drawn by the cameras as
upright figures. The LIDAR does not see them (it looks at the road surface 7 m ahead).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from hal.sim.world import World, right_normals

HEIGHT = 1.7  # m
WIDTH = 0.5


@dataclass(frozen=True)
class Pedestrian:
    en: NDArray[np.float64]  # where the feet are, east/north m
    color: tuple[int, int, int]  # clothes, BGR


def place_pedestrians(world: World) -> list[Pedestrian]:
    n = world.scenario.pedestrians
    if n <= 0:
        return []
    rng = np.random.default_rng(world.scenario.seeds.world * 97 + 11)
    c = world.route.curve
    normals = right_normals(c.points)
    out = []
    for _ in range(n):
        i = int(rng.integers(0, len(c.points)))
        half = world.route.widths[i] / 2
        # Most on the verge or the sidewalk, some crossing the road.
        off = rng.choice([-1.0, 1.0]) * (rng.uniform(half + 1.0, half + 4.0) if rng.random() < 0.75
                                         else rng.uniform(0.0, half))
        colour = tuple(int(v) for v in rng.integers(20, 230, 3))
        out.append(Pedestrian(c.points[i] + normals[i] * off, colour))  # type: ignore[arg-type]
    return out


def draw_pedestrians(img: NDArray[np.uint8], people: list[Pedestrian], project, to_vehicle: NDArray[np.float64]) -> None:
    """Draw the figures in front of the camera, far ones first. `project` maps (n, 3) vehicle
    points to pixels (PinholeCamera.project, NaN behind the camera); `to_vehicle` is the
    world -> vehicle 3x3."""
    if not people:
        return
    en = np.array([p.en for p in people])
    feet = en @ to_vehicle[:2, :2].T + to_vehicle[:2, 2]
    dist = np.hypot(feet[:, 0], feet[:, 1])
    sel = np.flatnonzero((dist < 60.0) & (dist > 1.0))
    if len(sel) == 0:
        return
    f = np.column_stack([feet[sel], np.zeros(len(sel))])
    dx, dz = np.array([WIDTH / 2, 0.0, 0.0]), np.array([0.0, 0.0, HEIGHT * 0.82])
    head = np.array([0.0, 0.0, HEIGHT - 0.12])
    pts = np.stack([f - dx, f + dx, f + dx + dz, f - dx + dz, f + head, f + head + [0.12, 0.0, 0.0]], axis=1)
    ij = project(pts.reshape(-1, 3)).reshape(-1, 6, 2)
    for m in np.argsort(-dist[sel]):
        q = ij[m]
        if not np.all(np.isfinite(q)) or np.abs(q).max() > 1e5:
            continue
        cv2.fillConvexPoly(img, np.round(q[:4]).astype(np.int32), people[sel[m]].color, cv2.LINE_AA)
        radius = max(1, int(abs(q[5, 0] - q[4, 0])))
        cv2.circle(img, (int(q[4, 0]), int(q[4, 1])), radius, (120, 150, 190), -1, cv2.LINE_AA)
