"""LMS291-S14 scans from the world (thesis 4.3): 181 beams over 90 deg at 0.5 deg, from the
front of the car, pitched to meet the ground about 7 m ahead.

Ranges are ray casts against the true road's height profile: the road surface (z = 0), a curb
of the preset's height at the road edge and a concrete barrier beyond it. A beam's height above
the surface, g(t) = z(t) - H(p(t)), is sampled from where the beam comes down to the tallest
object to where it meets the ground, and the first crossing is bisected to a micrometre, so a
range is the exact ray-ground, ray-curb-top or ray-curb-face distance. Reflectivity comes from
the surface under the hit (high on paint), plus the false highs of a shallow grazing angle.

`LidarSim` is a `hal.sick.emulator.scene.ScanSource` once bound to a pose (`ScanFeed`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hal.sim.ground import GroundRaster
from hal.sim.world import World
from modules.lanegeom import LidarCalibration

BEAMS = 181
START_DEG = 45.0
STEP_DEG = 0.5
MAX_RANGE = 80.0  # m
RANGE_NOISE = 0.01  # m, 1 sigma
FACE_REFLECTIVITY = 110
SAMPLES = 12
BISECT = 12
NEAR_SEGMENTS = 6  # segments kept per beam while bisecting (0.5 m chords: 3 m of edge)


@dataclass
class LidarSim:
    world: World
    ground: GroundRaster
    calibration: LidarCalibration
    seed: int
    _dirs: NDArray[np.float64] = field(init=False)

    def __post_init__(self) -> None:
        theta = np.radians(START_DEG + STEP_DEG * np.arange(BEAMS))
        body = np.column_stack([np.cos(theta), np.sin(theta), np.zeros(BEAMS)])
        self._dirs = body @ self.calibration.mount.body_to_vehicle().T  # vehicle axes
        pre = self.world.lanes[self.world.pieces[0].lane].preset
        self.curb = pre.curb_height
        self.barrier = (pre.barrier_offset, pre.barrier_offset + pre.barrier_width, pre.barrier_height) \
            if pre.barrier_offset > 0 else None

    def heights(self, sd: NDArray[np.float64]) -> NDArray[np.float64]:
        """Height of the surface at a signed distance from the road edge (+ outside)."""
        h = np.where(sd >= 0.0, self.curb, 0.0)
        if self.barrier is not None:
            b0, b1, bh = self.barrier
            h = np.where((sd >= b0) & (sd <= b1), bh, h)
        return h

    def rays(self, east: float, north: float, heading: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World origin (3,) and directions (181, 3) of the beams for the car at a pose."""
        h = np.radians(heading)
        c, s = np.cos(h), np.sin(h)
        rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # vehicle (x right, y fwd) -> e, n
        origin = rot @ self.calibration.mount.position + np.array([east, north, 0.0])
        return origin, self._dirs @ rot.T

    def scan_clean(self, east: float, north: float, heading: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(ranges m, NaN = no echo; hit points (181, 3) world; surface kind 0 ground 1 face 2 top)."""
        o, d = self.rays(east, north, heading)
        z0 = o[2]
        down = -d[:, 2]
        # Start the search just above the tallest object, so the beam is clear of it there.
        hmax = max(self.curb, self.barrier[2] if self.barrier else 0.0) + 0.01
        with np.errstate(divide="ignore"):
            t_ground = np.where(down > 1e-9, z0 / down, np.inf)
            t_top = np.where(down > 1e-9, np.maximum(0.0, (z0 - hmax) / down), np.inf)
        ok = np.isfinite(t_ground) & (t_top < MAX_RANGE)
        ranges = np.full(BEAMS, np.nan)
        kind = np.zeros(BEAMS, np.int8)
        if not ok.any():
            return ranges, np.full((BEAMS, 3), np.nan), kind
        if hmax <= 0.011:  # flat world: every beam ends on the ground
            ranges = np.where(ok & (t_ground < MAX_RANGE), t_ground, np.nan)
            return ranges, o[None, :] + ranges[:, None] * d, kind
        idx = np.flatnonzero(ok)
        far = o[None, :] + np.minimum(t_ground[idx], MAX_RANGE)[:, None] * d[idx]
        box = np.vstack([far[:, :2], o[None, :2]])
        margin = (self.barrier[1] if self.barrier else 0.0) + 0.5
        patch = self.world.road_near(box.min(axis=0) - margin, box.max(axis=0) + margin, coarse=True)

        def g(t: NDArray[np.float64], rows: NDArray[np.intp]) -> NDArray[np.float64]:
            p = o[None, :] + t[..., None] * d[rows][(slice(None),) + (None,) * (t.ndim - 1)]
            sd = patch.distance(p[..., :2].reshape(-1, 2)).reshape(t.shape)
            return p[..., 2] - self.heights(sd)

        # Beams whose ground hit is on the road with road all the way back to the tallest
        # object's height need no search (most beams): check both ends first.
        ends = np.stack([t_top[idx], t_ground[idx]], axis=1)
        g_ends = g(ends, idx)
        simple = (g_ends[:, 0] > 0) & (g_ends[:, 1] >= -1e-12) & (self.heights(np.array([-1.0]))[0] == 0.0)
        t_hit = np.where(simple, t_ground[idx], np.nan)
        hard = idx[~simple]
        if len(hard):
            a, b = t_top[hard], t_ground[hard]
            ts = a[:, None] + (b - a)[:, None] * np.linspace(0.0, 1.0, SAMPLES)[None, :]
            gs = g(ts, hard)
            below = gs <= 0.0
            first = np.argmax(below, axis=1)
            lo = ts[np.arange(len(hard)), np.maximum(first - 1, 0)]
            hi = ts[np.arange(len(hard)), first]
            at_start = first == 0  # already touching at the top: hit there
            # Bisect with only the few segments nearest each bracket (the road's edge there).
            mid_pts = o[None, :2] + (0.5 * (lo + hi))[:, None] * d[hard, :2]
            near = patch.nearest(mid_pts, NEAR_SEGMENTS)
            for _ in range(BISECT):
                mid = 0.5 * (lo + hi)
                p = o[None, :] + mid[:, None] * d[hard]
                gm = p[:, 2] - self.heights(patch.distance_among(p[:, :2], near))
                lo = np.where(gm > 0, mid, lo)
                hi = np.where(gm > 0, hi, mid)
            t_hit[~simple] = np.where(at_start, a, hi)
        ranges[idx] = np.where(t_hit < MAX_RANGE, t_hit, np.nan)
        pts = o[None, :] + ranges[:, None] * d
        surf_h = self.heights(patch.distance(np.nan_to_num(pts[:, :2])))
        kind = np.where(np.abs(pts[:, 2] - surf_h) > 1e-4, 1, np.where(surf_h > 0, 2, 0)).astype(np.int8)
        return ranges, pts, kind

    def scan(self, east: float, north: float, heading: float, index: int) -> tuple[NDArray[np.float64], NDArray[np.uint8]]:
        """A scan as the device reports it: noisy ranges (NaN = no echo) and reflectivity."""
        ranges, pts, kind = self.scan_clean(east, north, heading)
        rng = np.random.default_rng((self.seed, index))
        refl = self.ground.reflectivity_at(np.nan_to_num(pts[:, :2])).astype(np.float64)
        refl[kind == 1] = FACE_REFLECTIVITY
        # Shallow grazing angle: occasional false high intensities (thesis 4.3).
        _, d = self.rays(east, north, heading)
        graze = np.degrees(np.arcsin(np.clip(-d[:, 2], 1e-3, 1.0)))
        p_false = np.clip(0.03 * (8.0 / graze) ** 2, 0.0, 0.5)
        false_high = (rng.random(BEAMS) < p_false) & (kind != 1)
        refl[false_high] = rng.uniform(190, 255, int(false_high.sum()))
        refl += rng.normal(0.0, 4.0, BEAMS)
        refl[~np.isfinite(ranges)] = 0
        noisy = ranges + rng.normal(0.0, RANGE_NOISE, BEAMS)
        return noisy, np.clip(refl, 0, 255).astype(np.uint8)


@dataclass
class ScanFeed:
    """A ScanSource for the SICK emulator: scans of the LidarSim at the pose `pose()` gives."""

    sim: LidarSim
    pose: Callable[[], tuple[float, float, float] | None]  # (east, north, heading), None before the first

    def __call__(self, scan_index: int) -> tuple[NDArray[np.float64], NDArray[np.uint8]]:
        p = self.pose()
        if p is None:
            return np.full(BEAMS, np.nan), np.zeros(BEAMS, np.uint8)
        return self.sim.scan(*p, scan_index)
