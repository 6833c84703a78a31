"""The simulated world: the true road and the map the car believes (issue 8, thesis 10).

The true road is the RNDF's lane centrelines (modules.roadnet, local metric frame), with the
lanes of a two-lane segment rebuilt side by side at the scenario's lane width from the
segment's first lane, then optionally warped. The map is the raw RNDF with the map error
applied (offset, rotation, scale, warp): following it drifts off the true lane as thesis
Figure 28 shows for the a priori map.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hal.sim.distortion import MapDistortion, true_warp
from hal.sim.presets import Preset, preset
from hal.sim.route import Piece, pieces_from_lanes, pieces_from_mdf
from hal.sim.scenario import Scenario
from hal.vehicle.convert import wrap_heading
from modules.roadnet import LaneId, RoadGraph, RouteFileError, load_rndf
from modules.roadnet.centerline import Polyline

SPACING = 0.25  # m between centreline points


def right_normals(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit normals to the right of the direction of travel."""
    d = np.gradient(points, axis=0)
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    return np.column_stack([d[:, 1], -d[:, 0]])


def smooth_noise(s: NDArray[np.float64], wavelength: float, seed: int) -> NDArray[np.float64]:
    """Deterministic smooth noise in -1..1 along a distance `s` (three sinusoids)."""
    rng = np.random.default_rng(seed)
    out = np.zeros_like(s)
    for k, w in enumerate((0.55, 0.3, 0.15)):
        lam = wavelength / (1.0 + 1.7 * k)
        out += w * np.sin(2 * np.pi * s / lam + rng.uniform(0, 2 * np.pi))
    return out


@dataclass
class TrueLane:
    """One lane of the true road."""

    id: LaneId
    preset: Preset
    points: NDArray[np.float64]  # (N, 2) true centreline, east/north m
    widths: NDArray[np.float64]  # (N,) lane width at each point, m
    left_inner: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, bool))  # left edge borders a lane
    right_inner: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, bool))

    @property
    def segment(self) -> int:
        return self.id.a

    @property
    def curve(self) -> Polyline:
        return Polyline(self.points)

    def edges(self, extra: float | NDArray[np.float64] = 0.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Left and right edge polylines, pushed `extra` m outwards."""
        n = right_normals(self.points)
        half = (self.widths / 2 + extra)[:, None]
        return self.points - n * half, self.points + n * half


@dataclass
class RoutePath:
    """The route as one polyline with the lane width at each point."""

    curve: Polyline
    widths: NDArray[np.float64]

    def width_at(self, s: float) -> float:
        return float(np.interp(s, self.curve.s, self.widths))


class World:
    """The world of one scenario: true lanes, map lanes, the route on both, the start pose."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        rndf_path = scenario.resolve(scenario.rndf)
        self.graph = RoadGraph(load_rndf(rndf_path))
        self.frame = self.graph.frame
        self._check_rndf()
        warp = true_warp(scenario.true_warp, scenario.seeds.world + 101)
        self.lanes: dict[LaneId, TrueLane] = {}
        raw = {lid: g.curve.resample(SPACING) for lid, g in self.graph.lanes.items()}
        for lid, pts in self._side_by_side(raw).items():
            pre = preset(scenario.preset_for(lid.a))
            width = scenario.lane_width or pre.lane_width or self.graph.lanes[lid].width_m
            true_pts = Polyline(warp.apply(pts)).resample(SPACING)
            s = Polyline(true_pts).s
            widths = width + pre.width_variation * smooth_noise(s, 40.0, scenario.seeds.world * 1009 + lid.a)
            self.lanes[lid] = TrueLane(lid, pre, true_pts, widths)
        self._classify_edges()
        self.pieces = self._pieces()
        route_key = ("route", "mdf") if scenario.route.mdf else ("route", "lanes")
        if sum(p.s1 - p.s0 for p in self.pieces) < 1.0:  # one checkpoint, or the same one twice
            raise scenario.error(route_key, f"{'.'.join(route_key)}: the route is 0 m long; give two "
                                 "different checkpoints or lanes to drive between")
        first = self.graph.lanes[self.pieces[0].lane].curve.at(self.pieces[0].s0)
        self.map_distortion = MapDistortion(scenario.map_error, (float(first[0]), float(first[1])),
                                            scenario.seeds.world + 202)
        self.route = self._route_on(lambda lid: self.lanes[lid].points, true_widths=True)
        self.map_route = self._route_on(lambda lid: self.map_distortion.apply(raw[lid]), true_widths=False)
        self._segments()
        length = self.route.curve.length
        if scenario.start.s > length:  # start_pose would clip it to the end: say so instead
            raise scenario.error(("start", "s"), f"start.s: {scenario.start.s:g} m is beyond the end of the "
                                 f"route; give 0 to {length:.1f} m")

    # --- construction -------------------------------------------------------------------------

    def _check_rndf(self) -> None:
        """Refuse what the simulator cannot draw, at the scenario's `rndf:` line."""
        sc, path = self.scenario, self.graph.rndf.path
        if not self.graph.lanes:
            raise sc.error(("rndf",), f"rndf: {path} has no lanes")
        for lid, g in self.graph.lanes.items():
            n = len(g.lane.waypoints)
            if n < 2 or g.length < 2 * SPACING:  # no direction: normals and edges are undefined
                raise sc.error(("rndf",), f"rndf: lane {lid} of {path} has {n} waypoint{'s' * (n != 1)} over "
                               f"{g.length:.1f} m; the simulator needs every lane to have two distinct waypoints")
        segments = sorted({lid.a for lid in self.graph.lanes})
        for seg in sc.segment_presets:
            if seg not in segments:
                raise sc.error(("segment_presets", seg), f"segment_presets: segment {seg} is not in {path}; "
                               f"segments: {', '.join(map(str, segments))}")

    def _side_by_side(self, raw: dict[LaneId, NDArray[np.float64]]) -> dict[LaneId, NDArray[np.float64]]:
        """Lanes of a segment that run beside its first lane, rebuilt at one lane width apart."""
        out = dict(raw)
        by_seg: dict[int, list[LaneId]] = {}
        for lid in raw:
            by_seg.setdefault(lid.a, []).append(lid)
        for seg, ids in by_seg.items():
            ids.sort()
            first = ids[0]
            pre = preset(self.scenario.preset_for(seg))
            width = self.scenario.lane_width or pre.lane_width or self.graph.lanes[first].width_m
            base = raw[first]
            base_curve = Polyline(base)
            normals = right_normals(base)
            for rank, lid in enumerate(ids[1:], start=1):
                probe = raw[lid][:: max(1, len(raw[lid]) // 20)]
                proj = [base_curve.project(p) for p in probe]
                dists = np.array([p.distance for p in proj])
                if np.median(dists) > 1.6 * self.graph.lanes[first].width_m * rank:
                    continue  # not beside the first lane: leave it as drawn
                side = np.sign(np.median([p.lateral for p in proj])) or 1.0
                pts = base + normals * side * width * rank
                tangent_base = base[-1] - base[0]
                tangent = raw[lid][-1] - raw[lid][0]
                out[lid] = pts[::-1].copy() if float(tangent_base @ tangent) < 0 else pts
        return out

    def _classify_edges(self) -> None:
        """An edge is inner where, a little beyond it, another lane's surface lies."""
        for lid, lane in self.lanes.items():
            left, right = lane.edges(extra=0.4)
            lane.left_inner = np.zeros(len(left), bool)
            lane.right_inner = np.zeros(len(right), bool)
            for oid, other in self.lanes.items():
                if oid == lid:
                    continue
                lane.left_inner |= _inside(other, left)
                lane.right_inner |= _inside(other, right)

    def _pieces(self) -> list[Piece]:
        route = self.scenario.route
        key = ("route", "mdf") if route.mdf else ("route", "lanes")
        try:
            if route.mdf:
                return pieces_from_mdf(self.graph, str(self.scenario.resolve(route.mdf)))
            return pieces_from_lanes(self.graph, route.lanes or [str(sorted(self.graph.lanes)[0])])
        except RouteFileError:
            raise  # a bad MDF names its own file and line
        except ValueError as exc:
            raise self.scenario.error(key, f"{'.'.join(key)}: {exc}") from None

    def _route_on(self, points_of, true_widths: bool) -> RoutePath:
        chunks, widths = [], []
        for p in self.pieces:
            pts = points_of(p.lane)
            length = self.graph.lanes[p.lane].length
            curve = Polyline(pts)
            f0, f1 = p.s0 / max(length, 1e-9), p.s1 / max(length, 1e-9)
            s = np.arange(f0 * curve.length, f1 * curve.length, SPACING)
            if len(s) == 0:
                continue
            chunks.append(curve.at(s))
            lane = self.lanes[p.lane]
            widths.append(np.interp(s, Polyline(lane.points).s * (curve.length / max(lane.curve.length, 1e-9)),
                                    lane.widths) if true_widths else np.full(len(s), lane.widths.mean()))
        pts = np.vstack(chunks)
        keep = np.r_[True, np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-6]
        return RoutePath(Polyline(pts[keep]), np.concatenate(widths)[keep])

    def _segments(self) -> None:
        """All lane centreline segments with half widths, for signed distances to the road."""
        def chords(stride: int) -> tuple[NDArray[np.float64], ...]:
            a, b, ha, hb = [], [], [], []
            for lane in self.lanes.values():
                idx = np.r_[np.arange(0, len(lane.points) - 1, stride), len(lane.points) - 1]
                p, w = lane.points[idx], lane.widths[idx] / 2
                a.append(p[:-1])
                b.append(p[1:])
                ha.append(w[:-1])
                hb.append(w[1:])
            return np.vstack(a), np.vstack(b), np.concatenate(ha), np.concatenate(hb)

        self._a, self._b, self._ha, self._hb = chords(1)
        self._a2, self._b2, self._ha2, self._hb2 = chords(2)

    # --- queries ------------------------------------------------------------------------------

    def start_pose(self) -> tuple[float, float, float]:
        """(east, north, heading deg) where the car starts: on the true route."""
        st = self.scenario.start
        c = self.route.curve
        p = c.at(st.s)
        h = c.heading_at(st.s)
        right = np.array([np.cos(np.radians(h)), -np.sin(np.radians(h))])
        p = p + right * st.lateral
        return float(p[0]), float(p[1]), wrap_heading(float(h + st.heading_error))

    def road_near(self, lo: NDArray[np.float64], hi: NDArray[np.float64], coarse: bool = False) -> RoadPatch:
        """The lane segments that matter for points inside the box [lo, hi] (east, north).
        `coarse` joins every other centreline point (0.5 m chords: a few mm off on tight curves,
        half the work; the LIDAR uses it)."""
        a, b, ha, hb = (self._a2, self._b2, self._ha2, self._hb2) if coarse else (self._a, self._b, self._ha, self._hb)
        reach = float(hb.max()) + 0.5
        keep = ~((np.minimum(a, b) > hi + reach).any(axis=1) | (np.maximum(a, b) < lo - reach).any(axis=1))
        return RoadPatch(a[keep], b[keep], ha[keep], hb[keep])

    def road_distance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed distance of points to the road edge, m: negative on the road, + outside."""
        pts = np.asarray(points, float).reshape(-1, 2)
        return self.road_near(pts.min(axis=0), pts.max(axis=0)).distance(pts)

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(min, max) east/north of the true route (the ground is drawn around it)."""
        pts = self.route.curve.points
        return pts.min(axis=0), pts.max(axis=0)

    def to_latlon(self, en: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        en = np.asarray(en, float).reshape(-1, 2)
        return self.frame.to_latlon(en[:, 0], en[:, 1])


@dataclass(frozen=True)
class RoadPatch:
    """Lane centreline segments with half widths; `distance` is the signed distance to the road.

    Exact outside the road (the min over lanes of distance to the centreline minus half the
    width); on the road it is negative (its magnitude is only a bound there).
    """

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    ha: NDArray[np.float64]
    hb: NDArray[np.float64]

    def distances(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n, m) signed distance of each point to the road of each segment."""
        pts = np.asarray(points, float).reshape(-1, 2)
        ab = self.b - self.a
        l2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
        rel = pts[:, None, :] - self.a[None, :, :]
        t = np.clip(np.einsum("kij,ij->ki", rel, ab) / l2, 0.0, 1.0)
        dx = rel[..., 0] - t * ab[:, 0]
        dy = rel[..., 1] - t * ab[:, 1]
        return np.sqrt(dx * dx + dy * dy) - (self.ha + t * (self.hb - self.ha))

    def distance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        pts = np.asarray(points, float).reshape(-1, 2)
        if len(self.a) == 0:
            return np.full(len(pts), np.inf)
        return self.distances(pts).min(axis=1)

    def nearest(self, points: NDArray[np.float64], k: int) -> NDArray[np.intp]:
        """(n, k) indices of the k segments giving each point its smallest distances."""
        d = self.distances(points)
        k = min(k, d.shape[1])
        return np.argpartition(d, k - 1, axis=1)[:, :k]

    def distance_among(self, points: NDArray[np.float64], idx: NDArray[np.intp]) -> NDArray[np.float64]:
        """Signed distance of point i using only segments idx[i] (a few near it: cheap)."""
        pts = np.asarray(points, float).reshape(-1, 2)
        a, b = self.a[idx], self.b[idx]  # (n, k, 2)
        ab = b - a
        l2 = np.maximum((ab * ab).sum(axis=2), 1e-18)
        rel = pts[:, None, :] - a
        t = np.clip((rel * ab).sum(axis=2) / l2, 0.0, 1.0)
        dx = rel[..., 0] - t * ab[..., 0]
        dy = rel[..., 1] - t * ab[..., 1]
        d = np.sqrt(dx * dx + dy * dy) - (self.ha[idx] + t * (self.hb[idx] - self.ha[idx]))
        return d.min(axis=1)


def _inside(lane: TrueLane, pts: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether points lie on `lane`'s surface (subsampled centreline, fine for classification)."""
    c = lane.points[::4]
    w = lane.widths[::4]
    d = np.linalg.norm(pts[:, None, :] - c[None], axis=2)
    i = np.argmin(d, axis=1)
    return d[np.arange(len(pts)), i] < w[i] / 2 + 0.3
