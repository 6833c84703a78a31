"""The ground as a raster: colour and LIDAR reflectivity of every few centimetres of the area
around the route, drawn from the true road of the world and its site presets (thesis 10).

`GroundRaster` is the function ground_color(east, north) -> BGR, tabulated: rendering a camera
is then one perspective warp of this raster (hal.sim.render). It is built in row stripes (so
memory stays bounded), from periodic noise tiles (so it is seamless and deterministic), and
cached on disk per scenario (hal.sim.ground_cache).

Paint is drawn anti-aliased with sub-cell precision so its edges, bilinearly sampled, land
where the true lane lines are.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from hal.sim.presets import COBBLE, CONCRETE, GRAVEL, Surface
from hal.sim.textures import cobble_tile, noise_tile, sample_tile
from hal.sim.world import TrueLane, World, right_normals, smooth_noise
from modules.roadnet import LaneId

SHIFT = 4  # cv2 sub-pixel bits for drawing
EDGE_LINE_INSET = 0.15  # m from the road edge to the outer side of an edge line
PAINT_REFLECTIVITY = 210
STRIPE = 1024  # rows generated at a time
PAD = 48  # rows of overlap so blurs do not see stripe borders
DASH_ON, DASH_OFF = 3.0, 6.0


@dataclass(frozen=True)
class RasterGeometry:
    """World east/north <-> raster cell: cell (row, col) centre is at
    (e0 + (col + 0.5) * res, n1 - (row + 0.5) * res)."""

    e0: float
    n1: float
    res: float
    width: int
    height: int

    def world_to_cell(self) -> NDArray[np.float64]:
        """3x3 affine: [col, row, 1] = M @ [east, north, 1] (cell centres at integers)."""
        r = self.res
        return np.array([[1 / r, 0.0, -self.e0 / r - 0.5], [0.0, -1 / r, self.n1 / r - 0.5], [0.0, 0.0, 1.0]])

    def to_cells(self, en: NDArray[np.float64]) -> NDArray[np.float64]:
        en = np.asarray(en, float).reshape(-1, 2)
        return np.column_stack([(en[:, 0] - self.e0) / self.res - 0.5, (self.n1 - en[:, 1]) / self.res - 0.5])


def raster_geometry(world: World) -> RasterGeometry:
    g = world.scenario.ground
    lo, hi = world.bounds()
    lo, hi = lo - g.margin, hi + g.margin
    res = g.resolution
    # OpenCV's warps index rows and columns with 16-bit integers: stay below 32767 each.
    while ((hi - lo) / res).prod() > g.max_cells or ((hi - lo) / res).max() > 32000:
        res *= 1.25  # too big an area for the cell budget: coarser cells
    w, h = (int(np.ceil(v)) for v in (hi - lo) / res)
    return RasterGeometry(float(lo[0]), float(hi[1]), res, w, h)


@dataclass
class GroundRaster:
    """The tabulated ground: `bgr` (H, W, 3) uint8, `reflectivity` (H, W) uint8."""

    geometry: RasterGeometry
    bgr: NDArray[np.uint8]
    reflectivity: NDArray[np.uint8]
    far_color: tuple[int, int, int]

    def color_at(self, en: NDArray[np.float64]) -> NDArray[np.uint8]:
        """ground_color(east, north) -> BGR, bilinear, for (n, 2) points."""
        c = self.geometry.to_cells(en).astype(np.float32)
        n = len(c)
        cols = 1024  # remap wants fewer than 32767 rows and columns: lay the points out as a block
        pad = np.zeros(((-n) % cols, 2), np.float32) - 1e6
        block = np.vstack([c, pad]).reshape(-1, cols, 2)
        out = cv2.remap(self.bgr, block[..., 0], block[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                        borderValue=self.far_color)
        return out.reshape(-1, 3)[:n]

    def reflectivity_at(self, en: NDArray[np.float64]) -> NDArray[np.uint8]:
        c = np.round(self.geometry.to_cells(en)).astype(np.int64)
        ok = (c[:, 0] >= 0) & (c[:, 0] < self.geometry.width) & (c[:, 1] >= 0) & (c[:, 1] < self.geometry.height)
        out = np.full(len(c), 40, np.uint8)
        out[ok] = self.reflectivity[c[ok, 1], c[ok, 0]]
        return out


# --- drawing helpers ----------------------------------------------------------------------------


def _runs(flags: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """[start, end) index ranges where flags is true."""
    f = np.r_[False, flags, False].astype(np.int8)
    d = np.diff(f)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


class _Canvas:
    """A stripe of rows [r0, r1) of the raster, for cv2 drawing in world coordinates."""

    def __init__(self, geo: RasterGeometry, r0: int, r1: int) -> None:
        self.geo, self.r0, self.r1 = geo, r0, r1
        self.shape = (r1 - r0, geo.width)

    def px(self, en: NDArray[np.float64]) -> NDArray[np.int32]:
        c = self.geo.to_cells(en)
        c[:, 1] -= self.r0
        return np.round(c * (1 << SHIFT)).astype(np.int32)

    def mask(self) -> NDArray[np.uint8]:
        return np.zeros(self.shape, np.uint8)

    def strip(self, mask: NDArray[np.uint8], left: NDArray[np.float64], right: NDArray[np.float64]) -> None:
        """Fill the band between two polylines (quad by quad, so tight curves leave no holes)."""
        lp, rp = self.px(left), self.px(right)
        quads = np.stack([lp[:-1], lp[1:], rp[1:], rp[:-1]], axis=1)
        y = quads[..., 1] >> SHIFT
        keep = (y.max(axis=1) >= -2) & (y.min(axis=1) < self.shape[0] + 2)
        if keep.any():
            cv2.fillPoly(mask, list(quads[keep]), 255, cv2.LINE_AA, SHIFT)

    def band(self, mask: NDArray[np.uint8], pts: NDArray[np.float64], width_m: float) -> None:
        """A band of `width_m` centred on a polyline with exact box-filtered edges: a cell's
        coverage is 0.5 + (half width - distance) in cells, clipped to 0..1. So, sampled
        bilinearly, the half-level crossing is exactly on the band's edge (cv2's anti-aliased
        fills spread about half a cell outwards)."""
        res = self.geo.res
        c = self.geo.to_cells(pts)
        c[:, 1] -= self.r0
        half = width_m / 2 / res
        h, w = self.shape
        for k in range(0, max(1, len(c) - 1), 8):
            seg = c[k:k + 9]
            lo = np.floor(seg.min(axis=0) - half - 2).astype(int)
            hi = np.ceil(seg.max(axis=0) + half + 2).astype(int)
            x0, y0 = max(lo[0], 0), max(lo[1], 0)
            x1, y1 = min(hi[0], w), min(hi[1], h)
            if x0 >= x1 or y0 >= y1:
                continue
            yy, xx = np.mgrid[y0:y1, x0:x1]
            q = np.stack([xx.ravel(), yy.ravel()], axis=1).astype(float)
            a, b = seg[:-1], seg[1:]
            if len(a) == 0:
                a, b = seg, seg
            ab = b - a
            l2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
            rel = q[:, None, :] - a[None]
            t = np.clip(np.einsum("kij,ij->ki", rel, ab) / l2, 0.0, 1.0)
            dx = rel[..., 0] - t * ab[:, 0]
            dy = rel[..., 1] - t * ab[:, 1]
            dist = np.sqrt(dx * dx + dy * dy).min(axis=1)
            cov = np.clip(0.5 + half - dist, 0.0, 1.0).reshape(yy.shape)
            view = mask[y0:y1, x0:x1]
            np.maximum(view, np.round(cov * 255).astype(np.uint8), out=view)

    def line(self, mask: NDArray[np.uint8], pts: NDArray[np.float64], width_m: float) -> None:
        """A band of `width_m` centred on a polyline, drawn as a strip (exact edges)."""
        n = right_normals(pts)
        self.strip(mask, pts - n * width_m / 2, pts + n * width_m / 2)


def _cell_noise(geo: RasterGeometry, canvas: _Canvas, tile: NDArray[np.float32]) -> NDArray[np.float32]:
    rows = np.arange(canvas.r0, canvas.r1, dtype=np.int64)
    cols = np.arange(geo.width, dtype=np.int64)
    return sample_tile(tile, rows, cols)


# --- the generator ------------------------------------------------------------------------------


class GroundBuilder:
    """Draws the ground of a world, stripe by stripe."""

    def __init__(self, world: World, textured: bool = True) -> None:
        """`textured=False` leaves out grain, blotches, cracks and shadows: flat colours, for
        checking geometry to a fraction of a pixel."""
        self.world = world
        self.textured = textured
        self.geo = raster_geometry(world)
        res = self.geo.res
        seed = world.scenario.seeds.world
        self.fine = noise_tile(seed * 7 + 1, 1.0, max(2.0, 0.06 / res))
        self.mid = noise_tile(seed * 7 + 2, 0.4 / res, 5.0 / res)
        self.cobble = cobble_tile(seed * 7 + 3, res)
        self.light = world.scenario.lighting
        self.features = _Features(world)

    def build(self) -> GroundRaster:
        geo = self.geo
        bgr = np.empty((geo.height, geo.width, 3), np.uint8)
        refl = np.empty((geo.height, geo.width), np.uint8)
        for r0 in range(0, geo.height, STRIPE):
            r1 = min(geo.height, r0 + STRIPE)
            a0, a1 = max(0, r0 - PAD), min(geo.height, r1 + PAD)
            img, ref = self._stripe(_Canvas(geo, a0, a1))
            bgr[r0:r1] = img[r0 - a0: r0 - a0 + (r1 - r0)]
            refl[r0:r1] = ref[r0 - a0: r0 - a0 + (r1 - r0)]
        main = self.world.lanes[self.world.pieces[0].lane].preset
        far = tuple(int(v) for v in main.shoulder.color)
        return GroundRaster(geo, bgr, refl, far)  # type: ignore[arg-type]

    def _stripe(self, cv: _Canvas) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
        fine = _cell_noise(self.geo, cv, self.fine)
        mid = _cell_noise(self.geo, cv, self.mid)
        layers = self.features.layers(cv)
        img = np.zeros((*cv.shape, 3), np.float32)
        ref = np.zeros(cv.shape, np.float32)
        cover = np.zeros(cv.shape, np.float32)
        # Painter's order: shoulder first, each later layer over the ones before.
        for surface, mask, blur, ragged in layers:
            m = mask.astype(np.float32) / 255.0
            if blur > 0:
                m = cv2.GaussianBlur(m, (0, 0), blur / self.geo.res)
            if ragged > 0 and self.textured:
                # Overgrown edges: blotchy noise decides where grass has crept over the road.
                # Strongest within a metre or so of the edge, a few tufts elsewhere.
                wide = cv2.GaussianBlur(m, (0, 0), 0.6 / self.geo.res)
                zone = 0.3 + 4.0 * wide * (1.0 - wide)
                m = np.clip((m - 0.5) * 3.0 + 0.5 + ragged * zone * (1.6 * mid + 0.6 * fine), 0.0, 1.0)
            if not self.textured:
                tex = np.zeros((1, 1, 1), np.float32)
            elif surface is COBBLE:
                tex = self._cobble(cv)[..., None] * 22.0 + fine[..., None] * 6.0
            else:
                tex = fine[..., None] * surface.grain + mid[..., None] * surface.patches
            col = np.asarray(surface.color, np.float32)[None, None, :] + tex
            m3 = m[..., None]
            img = img * (1 - m3) + col * m3
            ref = ref * (1 - m) + surface.reflectivity * m
            cover = np.maximum(cover, m)
        if self.textured:
            img += self._cracks(cv)[..., None] * -45.0
            img *= (1.0 - self.light.shadow_depth * self.features.shadows(cv, self.geo.res))[..., None]
        return np.clip(img, 0, 255).astype(np.uint8), np.clip(ref, 0, 255).astype(np.uint8)

    def _cobble(self, cv: _Canvas) -> NDArray[np.float32]:
        return _cell_noise(self.geo, cv, self.cobble)

    def _cracks(self, cv: _Canvas) -> NDArray[np.float32]:
        mask = cv.mask()
        for poly in self.features.cracks:
            p = cv.px(poly)
            cv2.polylines(mask, [p], False, 255, 1, cv2.LINE_AA, SHIFT)
        return mask.astype(np.float32) / 255.0


@dataclass(frozen=True)
class PaintLine:
    """One painted stripe: its centre polyline (east, north), width, colour and kind."""

    points: NDArray[np.float64]
    width: float
    surface: Surface
    kind: str  # edge | center
    lane: LaneId


def paint_lines(world: World) -> list[PaintLine]:
    """Every stripe painted on the world's ground (ground truth for tests and TrueLanes)."""
    return _Features(world).paint


_WHITE = Surface((235, 238, 240), 4.0, 3.0, PAINT_REFLECTIVITY)


class _Features:
    """Everything drawn on the ground, decided once per world (seeded): surfaces, paint,
    curbs, barriers, sidewalks, cracks, trees and poles."""

    def __init__(self, world: World) -> None:
        self.world = world
        rng = np.random.default_rng(world.scenario.seeds.world * 31 + 5)
        self.cracks: list[NDArray[np.float64]] = []
        self.trees: list[tuple[NDArray[np.float64], float]] = []  # shadow centre, radius
        self.poles: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []  # shadow from, to
        light = world.scenario.lighting
        away = np.radians(light.sun_azimuth + 180.0)
        self.shadow_dir = np.array([np.sin(away), np.cos(away)])
        self.shadow_len = 1.0 / np.tan(np.radians(light.sun_elevation))  # per m of height
        self.paint: list[PaintLine] = []
        # Where the route jumps from one lane's end to the next lane's entry (an intersection
        # or a lane change): pave the gap so the route never crosses grass.
        pts, w = world.route.curve.points, world.route.widths
        gaps = np.flatnonzero(np.linalg.norm(np.diff(pts, axis=0), axis=1) > 0.6)
        self.joins = [(pts[i], pts[i + 1], float(w[i])) for i in gaps]
        for lane in world.lanes.values():
            self._decorate(lane, rng)
            self.paint.extend(self._paint_lines(lane))

    def _decorate(self, lane: TrueLane, rng: np.random.Generator) -> None:
        pre = lane.preset
        s = lane.curve.s
        length = s[-1]
        n = right_normals(lane.points)
        for _ in range(rng.poisson(pre.cracks_per_100m * length / 100.0)):
            i = rng.integers(0, len(s))
            p = lane.points[i] + n[i] * rng.uniform(-0.45, 0.45) * lane.widths[i]
            steps = rng.normal(0, 0.06, (int(rng.integers(15, 60)), 2))
            steps[:, :] += rng.normal(0, 0.05, 2)
            self.cracks.append(p + np.cumsum(steps, axis=0))
        for _ in range(rng.poisson(pre.trees_per_100m * length / 100.0)):
            i = rng.integers(0, len(s))
            side = rng.choice([-1.0, 1.0])
            base = lane.points[i] + n[i] * side * (lane.widths[i] / 2 + rng.uniform(2.0, 7.0))
            height = rng.uniform(5.0, 12.0)
            centre = base + self.shadow_dir * height * self.shadow_len * 0.6
            self.trees.append((centre, rng.uniform(1.5, 3.5)))
        for _ in range(rng.poisson(pre.poles_per_100m * length / 100.0)):
            i = rng.integers(0, len(s))
            side = rng.choice([-1.0, 1.0])
            base = lane.points[i] + n[i] * side * (lane.widths[i] / 2 + rng.uniform(1.0, 3.0))
            self.poles.append((base, base + self.shadow_dir * rng.uniform(5.0, 9.0) * self.shadow_len))

    def layers(self, cv: _Canvas) -> list[tuple[Surface, NDArray[np.uint8], float, float]]:
        """(surface, mask, blur m, raggedness 0..1) in drawing order."""
        out: dict[str, tuple[Surface, NDArray[np.uint8], float, float]] = {}

        def layer(key: str, surface: Surface, blur: float, ragged: float = 0.0) -> NDArray[np.uint8]:
            if key not in out:
                out[key] = (surface, cv.mask(), blur, ragged)
            return out[key][1]

        lanes = list(self.world.lanes.values())
        # Shoulder everywhere, per preset of the first lane (the site).
        base = lanes[0].preset.shoulder
        layer("shoulder", base, 0.0)[:] = 255
        for lane in lanes:
            self._sidewalk(cv, lane, layer)
        for lane in lanes:
            self._road(cv, lane, layer)
        first = self.world.lanes[self.world.pieces[0].lane].preset
        join_mask = layer(f"road:{first.name}", first.road, first.edge_soft, min(1.0, first.edge_ragged))
        for a, b, w in self.joins:
            d = (b - a) / max(float(np.linalg.norm(b - a)), 1e-9)
            n = np.array([d[1], -d[0]]) * w / 2
            cv.strip(join_mask, np.array([a - n, b - n]), np.array([a + n, b + n]))
            for c in (a, b):
                p = cv.px(c[None])[0]
                cv2.circle(join_mask, (int(p[0]), int(p[1])), int(w / 2 / cv.geo.res * (1 << SHIFT)), 255, -1,
                           cv2.LINE_AA, SHIFT)
        for lane in lanes:
            self._curb_barrier(cv, lane, layer)
        for line in self.paint:
            cv.band(layer(f"paint:{line.kind}", line.surface, 0.0), line.points, line.width)
        return list(out.values())

    def _road(self, cv: _Canvas, lane: TrueLane, layer) -> None:
        pre = lane.preset
        s = lane.curve.s
        ragged = np.zeros_like(s)
        if pre.edge_ragged > 0:
            seed = lane.id.a * 1000 + lane.id.b
            ragged = pre.edge_ragged * (0.5 + 0.5 * smooth_noise(s, 9.0, seed)) * (
                0.6 + 0.4 * smooth_noise(s, 2.3, seed + 1))
        n = right_normals(lane.points)
        half = lane.widths / 2
        # Inner edges (towards the next lane) overlap it a little so no seam shows.
        left = lane.points - n * np.where(lane.left_inner, half + 0.2, half - ragged)[:, None]
        right = lane.points + n * np.where(lane.right_inner, half + 0.2, half - ragged)[:, None]
        surface = GRAVEL if pre.gravel_segments and lane.segment % 2 == 0 else pre.road
        key = "gravel" if surface is GRAVEL else f"road:{pre.name}"
        mask = layer(key, surface, pre.edge_soft, min(1.0, pre.edge_ragged))
        cv.strip(mask, left, right)
        if pre.cobble_fraction > 0:
            period = 60.0
            cob = (s % period) < pre.cobble_fraction * period
            cm = layer("cobble", COBBLE, 0.03)
            for a, b in _runs(cob):
                cv.strip(cm, left[a:b + 1], right[a:b + 1])

    def _outer_band(self, cv: _Canvas, lane: TrueLane, mask: NDArray[np.uint8], start: float, width: float) -> None:
        n = right_normals(lane.points)
        half = lane.widths / 2
        for side, inner in ((-1.0, lane.left_inner), (1.0, lane.right_inner)):
            a_off = half + start
            b_off = half + start + width
            for a, b in _runs(~inner):
                p = lane.points[a:b + 1]
                q = n[a:b + 1] * side
                cv.strip(mask, p + q * a_off[a:b + 1, None], p + q * b_off[a:b + 1, None])

    def _sidewalk(self, cv: _Canvas, lane: TrueLane, layer) -> None:
        pre = lane.preset
        if pre.sidewalk_offset > 0:
            self._outer_band(cv, lane, layer("sidewalk", CONCRETE, 0.02), pre.sidewalk_offset, pre.sidewalk_width)

    def _curb_barrier(self, cv: _Canvas, lane: TrueLane, layer) -> None:
        pre = lane.preset
        if pre.curb_width > 0:
            self._outer_band(cv, lane, layer("curb", CONCRETE, 0.0), 0.0, pre.curb_width)
        if pre.barrier_offset > 0:
            self._outer_band(cv, lane, layer("barrier", CONCRETE, 0.0), pre.barrier_offset, pre.barrier_width)

    def _paint_lines(self, lane: TrueLane) -> list[PaintLine]:
        """The painted stripes of a lane: outer edge lines (white) and the centre line between
        opposing lanes (drawn by the segment's first lane only, so it is drawn once)."""
        pre = lane.preset
        s = lane.curve.s
        painted = s <= pre.paint_fraction * s[-1] + 1e-9
        n = right_normals(lane.points)
        half = lane.widths / 2
        pw = pre.paint_width
        out: list[PaintLine] = []
        if pre.paint_edges:
            off = half - EDGE_LINE_INSET - pw / 2
            for side, inner in ((-1.0, lane.left_inner), (1.0, lane.right_inner)):
                for a, b in _runs(painted & ~inner):
                    pts = lane.points[a:b + 1] + side * n[a:b + 1] * off[a:b + 1, None]
                    out.append(PaintLine(pts, pw, _WHITE, "edge", lane.id))
        first = min(lid.b for lid in self.world.lanes if lid.a == lane.id.a)
        if pre.paint_center and lane.id.b == first:
            colour = Surface(pre.center_color, 4.0, 3.0, PAINT_REFLECTIVITY)
            on = painted & ((s % (DASH_ON + DASH_OFF)) < DASH_ON) if pre.center_dashed else painted
            for side, inner in ((-1.0, lane.left_inner), (1.0, lane.right_inner)):
                for a, b in _runs(on & inner):
                    pts = lane.points[a:b + 1] + side * n[a:b + 1] * half[a:b + 1, None]
                    out.append(PaintLine(pts, pw, colour, "center", lane.id))
        return out

    def shadows(self, cv: _Canvas, res: float) -> NDArray[np.float32]:
        mask = cv.mask()
        rng = np.random.default_rng(len(self.trees))
        for centre, radius in self.trees:
            for _ in range(4):  # a few overlapping discs make a crown
                c = centre + rng.normal(0, radius * 0.35, 2)
                p = cv.px(c[None])[0]
                cv2.circle(mask, (int(p[0]), int(p[1])), int(radius * 0.7 / res * (1 << SHIFT)), 255, -1,
                           cv2.LINE_AA, SHIFT)
        for a, b in self.poles:
            cv.line(mask, np.array([a, b]), 0.22)
        m = mask.astype(np.float32) / 255.0
        hard = any(lane.preset.hard_shadows for lane in self.world.lanes.values())
        return m if hard else cv2.GaussianBlur(m, (0, 0), 0.25 / res)
