"""Synthetic camera frames and LIDAR scans with known lines, for tests, the bench and the
evaluation until the simulator's renderer is in (issue 9). Cameras render through lanegeom's
PinholeCamera: every pixel is mapped to the ground and painted by what lies there.

The road is described in the local frame by its left and right edges (fits); paint lines are
fits with a width and a dash pattern. Everything is deterministic for a given seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from modules.lanegeom import (
    CameraCalibration,
    Fit,
    Intrinsics,
    LidarCalibration,
    Mount,
    PinholeCamera,
)
from topics.messages.sensors import LidarScan

ASPHALT = (92, 94, 96)
GRASS = (45, 110, 70)
CONCRETE = (150, 155, 158)
WHITE = (235, 235, 235)
YELLOW = (40, 200, 230)
SKY = (230, 200, 170)


@dataclass(frozen=True)
class Paint:
    fit: Fit
    width: float = 0.12
    colour: tuple[int, int, int] = WHITE
    dash: tuple[float, float] | None = None  # (on, off) m; None = solid


@dataclass(frozen=True)
class Road:
    """A road in the local frame: edges, paint, surfaces and what makes it hard."""

    left: Fit
    right: Fit
    paint: tuple[Paint, ...] = ()
    road: tuple[int, int, int] = ASPHALT
    shoulder: tuple[int, int, int] = GRASS
    road_grain: float = 6.0  # grey levels of per-pixel noise on the road
    shoulder_grain: float = 22.0
    patches: float = 8.0  # grey levels of 1-5 m blotches everywhere
    shadows: int = 0  # dark bands across the road (tree shadows)
    cracks: int = 0  # dark thin cracks on the road
    seed: int = 0
    extra_edges: tuple[Fit, ...] = field(default=())  # sidewalk-like parallel edges (bright strips)

    def truth_lines(self) -> list[Fit]:
        return [p.fit for p in self.paint]

    def truth_edges(self) -> list[Fit]:
        return [self.left, self.right]


def two_lane_road(curvature: float = 0.0, offset: float = 0.0, lane: float = 3.6, heading: float = 0.0,
                  margin: float = 0.4, **kw) -> Road:
    """A two-lane road centred `offset` m right of the vehicle: white edge lines, a dashed
    yellow centre line, and `margin` m of pavement outside the edge lines."""
    def line(c: float) -> Fit:
        return Fit(a=curvature, b=heading, c=offset + c, valid_length=60.0)

    paint = kw.pop("paint", None)
    if paint is None:
        paint = (Paint(line(-lane)), Paint(line(0.0), colour=YELLOW, dash=(3.0, 6.0)), Paint(line(lane)))
    return Road(left=line(-lane - margin), right=line(lane + margin), paint=tuple(paint), **kw)


def dexter_camera(yaw: float = 0.0, size: tuple[int, int] = (640, 480), focal_mm: float = 4.5,
                  pitch: float = -8.0, x: float = 0.0, z: float = 2.0, roll: float = 0.0) -> PinholeCamera:
    """A DEXTER-like front camera: 1/4" CCD, 640x480, 4.5 mm lens (6 and 8 mm on the others), 2 m up."""
    return PinholeCamera(Intrinsics.from_lens(focal_mm, (3.6, 2.7), size), Mount(x=x, y=1.5, z=z, pitch=pitch,
                                                                                  roll=roll, yaw=yaw), size)


def side_camera(left: bool, size: tuple[int, int] = (640, 480)) -> PinholeCamera:
    """A side camera on the roof: 2 mm lens, aimed down, out and slightly forward (thesis 4.2)."""
    sign = -1.0 if left else 1.0
    return PinholeCamera(Intrinsics.from_lens(2.0, (3.6, 2.7), size),
                         Mount(x=sign * 0.9, y=0.5, z=2.3, pitch=-50.0, yaw=sign * 70.0), size)


class GroundGrid:
    """Ground x, y of every pixel of one calibration (cached across frames)."""

    def __init__(self, cal: CameraCalibration) -> None:
        w, h = cal.size
        jj, ii = np.mgrid[0:h, 0:w]
        self.xy = cal.image_to_ground(np.column_stack([ii.ravel(), jj.ravel()]), undistorted=True).reshape(h, w, 2)
        self.cal = cal


def render(road: Road, grid: GroundGrid, frame_seed: int = 0) -> np.ndarray:
    """A BGR frame of the road as the calibrated camera sees it."""
    rng = np.random.default_rng(road.seed * 7919 + frame_seed)
    x, y = grid.xy[..., 0], grid.xy[..., 1]
    sky = ~np.isfinite(x)
    x = np.where(sky, 0.0, x)
    y = np.where(sky, 1e3, y)
    h, w = x.shape
    on_road = (x >= road.left.x_at(y)) & (x <= road.right.x_at(y))
    img = np.empty((h, w, 3), np.float32)
    img[:] = road.shoulder
    img[on_road] = road.road
    grain = np.where(on_road, road.road_grain, road.shoulder_grain)
    # Blotches: a smooth ground-fixed pattern (world noise), so it moves with the scene.
    blot = _ground_noise(x, y, road.seed) * road.patches
    img += (blot + rng.normal(0.0, 1.0, (h, w)) * grain)[..., None]
    for extra in road.extra_edges:
        strip = np.abs(x - extra.x_at(y)) < 0.9
        img[strip] = CONCRETE
    for p in road.paint:
        on = np.abs(x - p.fit.x_at(y)) <= p.width / 2
        if p.dash:
            on &= np.mod(y, p.dash[0] + p.dash[1]) < p.dash[0]
        img[on] = p.colour
    for k in range(road.shadows):
        y0 = 6.0 + 9.0 * k + rng.uniform(0, 4)
        band = (y > y0) & (y < y0 + rng.uniform(1.0, 3.0)) & (x > rng.uniform(-8, 0)) & (x < rng.uniform(0, 8))
        img[band] *= 0.45
    for _ in range(road.cracks):
        x0, y0 = rng.uniform(-3, 3), rng.uniform(5, 30)
        ang = rng.uniform(-0.6, 0.6)
        along = (y - y0) * np.cos(ang) + (x - x0) * np.sin(ang)
        across = -(y - y0) * np.sin(ang) + (x - x0) * np.cos(ang)
        crack = (np.abs(across) < 0.04) & (np.abs(along) < rng.uniform(3, 10)) & on_road
        img[crack] *= 0.5
    img[sky] = SKY
    return np.clip(img, 0, 255).astype(np.uint8)


def _ground_noise(x: np.ndarray, y: np.ndarray, seed: int) -> np.ndarray:
    """Smooth noise fixed to the ground, about -1..1, wavelengths 1-5 m (sum of sines)."""
    rng = np.random.default_rng(seed + 17)
    out = np.zeros_like(x)
    for _ in range(4):
        kx, ky = rng.uniform(0.6, 3.0, 2)
        ph = rng.uniform(0, 2 * np.pi)
        out += np.sin(kx * x + ky * y + ph)
    return out / 4.0


def road_lidar(height: float = 1.6, meet: float = 7.0, y: float = 2.0) -> LidarCalibration:
    """DEXTER's road LIDAR: pitched down to meet the ground about 7 m ahead (Appendix B)."""
    pitch = -float(np.degrees(np.arctan2(height, meet)))
    return LidarCalibration("road", Mount(x=0.0, y=y, z=height, pitch=pitch))


@dataclass(frozen=True)
class LidarRoad:
    """A road for the LIDAR: curbs at the edges (height 0 = none) and paint reflectivities."""

    left: float = -3.6
    right: float = 3.6
    curb_height: float = 0.15
    paint_x: tuple[float, ...] = (0.0,)
    paint_width: float = 0.12
    road_refl: int = 55
    paint_refl: int = 200
    shoulder_refl: int = 40
    noise: float = 0.01  # m range noise
    refl_noise: float = 6.0
    grazing_glare: float = 0.0  # extra reflectivity for beams shallower than `glare_below` (false highs)
    glare_below: float = 6.0  # deg


def lidar_scan(road: LidarRoad, cal: LidarCalibration, rng: np.random.Generator, stamp: int = 0,
               start: float = 45.0, res: float = 0.5, n: int = 181) -> LidarScan:
    """Raycast one scan against flat road, curbs (vertical faces, raised shoulders) and paint."""
    theta = np.radians(start + res * np.arange(n))
    rot = cal.mount.body_to_vehicle()
    d = np.column_stack([np.cos(theta), np.sin(theta), np.zeros(n)]) @ rot.T
    o = cal.mount.position
    ranges = np.full(n, np.nan)
    hit_z = np.zeros(n)
    hit_x = np.zeros(n)
    for k in range(n):
        dz = d[k, 2]
        if dz >= -1e-6:
            continue
        t = -o[2] / dz  # road plane z = 0
        px = o[0] + t * d[k, 0]
        if road.left <= px <= road.right or road.curb_height <= 0:
            ranges[k], hit_x[k] = t, px
            continue
        t2 = (road.curb_height - o[2]) / dz  # raised shoulder plane
        px2 = o[0] + t2 * d[k, 0]
        if px2 < road.left or px2 > road.right:
            ranges[k], hit_x[k], hit_z[k] = t2, px2, road.curb_height
        else:  # the curb face
            xf = road.left if px < road.left else road.right
            tf = (xf - o[0]) / d[k, 0]
            ranges[k], hit_x[k], hit_z[k] = tf, xf, o[2] + tf * dz
    refl = np.where((hit_x >= road.left) & (hit_x <= road.right), road.road_refl, road.shoulder_refl).astype(float)
    for px in road.paint_x:
        refl[np.abs(hit_x - px) <= road.paint_width / 2 + 0.02] = road.paint_refl
    graze = np.degrees(np.arcsin(np.clip(-d[:, 2], 0, 1)))
    glint = (graze < road.glare_below) & (np.arange(n) % 12 == 0)  # isolated specular glints
    refl[glint] += road.grazing_glare
    ranges = ranges + rng.normal(0, road.noise, n)
    refl = np.clip(refl + rng.normal(0, road.refl_noise, n), 0, 255)
    flags = np.where(np.isfinite(ranges), 0, 0x1FFF).astype(np.uint16)
    return LidarScan(stamp=stamp, ranges=ranges.astype(np.float32), flags=flags, reflectivity=refl.astype(np.uint8),
                     start_angle=start, resolution=res)
