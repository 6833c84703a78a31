"""Curbs and concrete barriers as the cameras see them (thesis 10.5: the NQE's curbs and
barriers): vertical faces and the barrier's top, drawn over the ground far to near. The ground
raster stays flat; the LIDAR has its own exact height profile (hal.sim.lidar).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from hal.sim.world import World, right_normals

CHUNK = 8  # centreline points (0.25 m apart) per drawn piece: 2 m
MAX_RANGE = 60.0  # m


LINE = cv2.LINE_AA
SHADES = 4  # shading levels: quads of one level and kind are filled in one call


@dataclass(frozen=True)
class Raised:
    """Quads in world coordinates (n, 4, 3) with a colour each (n, 3): faces first in drawing
    order (their `group` is lower), then tops."""

    quads: NDArray[np.float64]
    colors: NDArray[np.float64]
    group: NDArray[np.int64] = None  # type: ignore[assignment]
    centres: NDArray[np.float64] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.group is None:
            # Quantise the colours so each (kind, shade) group is one fillPoly call.
            grey = self.colors.mean(axis=1) if len(self.colors) else np.zeros(0)
            object.__setattr__(self, "group", np.round(grey / 255.0 * (SHADES * 4)).astype(np.int64))
        object.__setattr__(self, "centres", self.quads[..., :2].mean(axis=1) if len(self.quads) else np.zeros((0, 2)))


def raised_quads(world: World) -> Raised:
    quads: list[NDArray[np.float64]] = []
    colors: list[NDArray[np.float64]] = []
    light = world.scenario.lighting
    az, el = np.radians(light.sun_azimuth), np.radians(light.sun_elevation)
    sun = np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)])
    for lane in world.lanes.values():
        pre = lane.preset
        if pre.curb_height <= 0 and pre.barrier_offset <= 0:
            continue
        n = right_normals(lane.points)
        half = lane.widths / 2
        for side, inner in ((-1.0, lane.left_inner), (1.0, lane.right_inner)):
            idx = np.arange(0, len(lane.points) - CHUNK, CHUNK)
            idx = idx[~inner[idx] & ~inner[idx + CHUNK]]
            if len(idx) == 0:
                continue
            a, b = lane.points[idx], lane.points[idx + CHUNK]
            na, nb = n[idx] * side, n[idx + CHUNK] * side
            ha, hb = half[idx], half[idx + CHUNK]
            # The face looks back at the road: its normal points inwards.
            shade = 0.55 + 0.45 * np.clip(-(na @ sun[:2]), 0.0, 1.0)
            if pre.curb_height > 0:
                _faces(quads, colors, a + na * ha[:, None], b + nb * hb[:, None], 0.0, pre.curb_height,
                       np.full(3, 150.0), shade)
            if pre.barrier_offset > 0:
                off_a, off_b = ha + pre.barrier_offset, hb + pre.barrier_offset
                pa, pb = a + na * off_a[:, None], b + nb * off_b[:, None]
                _faces(quads, colors, pa, pb, pre.curb_height, pre.barrier_height, np.full(3, 165.0), shade)
                top_a = a + na * (off_a + pre.barrier_width)[:, None]
                top_b = b + nb * (off_b + pre.barrier_width)[:, None]
                h = np.full((len(pa), 1), pre.barrier_height)
                quads.append(np.stack([np.hstack([pa, h]), np.hstack([pb, h]), np.hstack([top_b, h]),
                                       np.hstack([top_a, h])], axis=1))
                colors.append(np.tile(np.full(3, 175.0), (len(pa), 1)) * (0.7 + 0.3 * np.sin(el)))
    if not quads:
        return Raised(np.zeros((0, 4, 3)), np.zeros((0, 3)))
    return Raised(np.concatenate(quads), np.concatenate(colors))


def _faces(quads: list, colors: list, pa: NDArray[np.float64], pb: NDArray[np.float64], z0: float, z1: float,
           base: NDArray[np.float64], shade: NDArray[np.float64]) -> None:
    lo, hi = np.full((len(pa), 1), z0), np.full((len(pa), 1), z1)
    quads.append(np.stack([np.hstack([pa, lo]), np.hstack([pb, lo]), np.hstack([pb, hi]), np.hstack([pa, hi])], axis=1))
    colors.append(base[None, :] * shade[:, None])


def draw_raised(img: NDArray[np.uint8], raised: Raised, project, to_vehicle: NDArray[np.float64],
                camera_xy: NDArray[np.float64]) -> None:
    """Draw the quads near the camera, faces before tops, one fillPoly per colour group.
    `project`: (n, 3) vehicle points to pixels (NaN behind the camera); `to_vehicle`: world ->
    vehicle 3x3; `camera_xy`: the camera's (x, y) on the car."""
    if len(raised.quads) == 0:
        return
    car = np.linalg.inv(to_vehicle)[:2, 2]
    sel = np.flatnonzero(np.sum((raised.centres - car) ** 2, axis=1) < (MAX_RANGE + 5.0) ** 2)
    if len(sel) == 0:
        return
    q = raised.quads[sel]
    flat = q[..., :2].reshape(-1, 2)
    v = flat @ to_vehicle[:2, :2].T + to_vehicle[:2, 2]
    ij = project(np.column_stack([v, q[..., 2].reshape(-1)])).reshape(-1, 4, 2)
    h, w = img.shape[:2]
    with np.errstate(invalid="ignore"):
        lo, hi = ij.min(axis=1), ij.max(axis=1)  # (n, 2); NaN where a corner is behind
        good = (lo[:, 0] > -1e5) & (lo[:, 1] > -1e5) & (hi[:, 0] < 1e5) & (hi[:, 1] < 1e5)
        good &= (hi[:, 0] >= 0) & (lo[:, 0] < w) & (hi[:, 1] >= 0) & (lo[:, 1] < h)
    if not good.any():
        return
    polys = np.round(ij[good]).astype(np.int32)
    groups, colors = raised.group[sel][good], raised.colors[sel][good]
    kinds = np.where(q[good, 0, 2] == q[good, 2, 2], 1, 0)  # tops are level quads
    for kind in (0, 1):
        for g in np.unique(groups[kinds == kind]):
            m = (groups == g) & (kinds == kind)
            color = tuple(float(c) for c in colors[m].mean(axis=0))
            cv2.fillPoly(img, list(polys[m]), color, LINE)
