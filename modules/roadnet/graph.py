"""The road graph: lanes as smooth centrelines in a local metric frame, joined by exits.

This is what the Global Mapper stores (thesis 5.1, 9.1): a high-resolution path per RNDF lane,
here interpolated automatically from the waypoints (`centerline`). Lanes are nodes; exits from
a lane's waypoints to another lane's (or a zone perimeter's) points are the edges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from modules.roadnet.centerline import Polyline, Projection, catmull_rom
from modules.roadnet.errors import Issue, RndfError
from modules.roadnet.ltp import LocalTangentPlane
from modules.roadnet.model import Exit, Lane, LaneId, Rndf, Waypoint, Wid

#: Lane width used when the RNDF gives none (DARPA's 12 ft default), m.
DEFAULT_LANE_WIDTH_M = 12 * 0.3048

#: Farthest a point may be from the map's reference, m. An Urban Challenge course is a few km
#: across; a plane map of a wider area is distorted, and 90 degrees away it breaks down.
MAX_MAP_RADIUS_M = 200_000.0


@dataclass(frozen=True)
class LaneGeometry:
    """One lane in the local frame: its waypoints, its centreline and where each waypoint is."""

    lane: Lane
    waypoints_en: NDArray[np.float64]  # (N, 2) east, north, m
    curve: Polyline  # dense centreline through the waypoints
    waypoint_s: NDArray[np.float64]  # distance along the centreline of each waypoint, m

    @property
    def id(self) -> LaneId:
        return self.lane.id

    @property
    def width_m(self) -> float:
        return self.lane.width_m or DEFAULT_LANE_WIDTH_M

    @property
    def length(self) -> float:
        return self.curve.length

    def sample(self, spacing: float = 1.0) -> NDArray[np.float64]:
        """(M, 2) centreline points every `spacing` m, first and last waypoint included."""
        return self.curve.resample(spacing)

    def project(self, point_en: ArrayLike) -> Projection:
        """Distance along, lateral offset (+ right) and foot point of `point_en`."""
        return self.curve.project(point_en)

    def s_of(self, wid: Wid) -> float:
        """Distance along the centreline of one of this lane's waypoints."""
        if wid.lane != self.id or not 1 <= wid.c <= len(self.waypoint_s):
            raise KeyError(f"{wid} is not a waypoint of lane {self.id}")
        return float(self.waypoint_s[wid.c - 1])


@dataclass(frozen=True)
class Successor:
    """Leaving lane `exit.start.lane` at `exit.start` onto `exit.end`."""

    exit: Exit
    lane: LaneId  # the lane (or zone perimeter, `z.0`) entered
    s_from: float  # distance along the lane left at the exit waypoint, m
    s_to: float  # distance along the lane entered at its entry waypoint (0 for a zone), m


class RoadGraph:
    """Lanes of an RNDF in one local tangent plane, with their exits.

    Raises RndfError if a point is more than `MAX_MAP_RADIUS_M` from the reference.
    """

    def __init__(self, rndf: Rndf, origin: tuple[float, float] | None = None) -> None:
        self.rndf = rndf
        points = rndf.points()
        if origin is None:
            lats = [p.lat for p in points.values()] or [0.0]
            lons = [p.lon for p in points.values()] or [0.0]
            origin = (float(np.mean(lats)), float(np.mean(lons)))
        self.frame = LocalTangentPlane(*origin)
        self._check_extent(points)
        self.lanes: dict[LaneId, LaneGeometry] = {}
        for lane in rndf.lanes:
            if not lane.waypoints:
                continue
            en = self.frame.to_en([w.lat for w in lane.waypoints], [w.lon for w in lane.waypoints])
            dense, knots = catmull_rom(en)
            curve = Polyline(dense)
            ws = curve.s[knots]
            self.lanes[lane.id] = LaneGeometry(lane, en, curve, ws)
        self.points_en = {wid: self.frame.to_en(p.lat, p.lon) for wid, p in points.items()}
        self._out: dict[LaneId, list[Successor]] = {lid: [] for lid in self.lanes}
        for e in rndf.exits:
            if e.start.lane in self._out:
                self._out[e.start.lane].append(self._successor(e))

    def _check_extent(self, points: dict[Wid, Waypoint]) -> None:
        """RndfError at the first point too far from the reference for a plane map."""
        if not points:
            return
        pts = list(points.values())
        dist = self.frame.distance_m([p.lat for p in pts], [p.lon for p in pts])
        far = np.flatnonzero(dist > MAX_MAP_RADIUS_M)
        if len(far):
            i = min(far, key=lambda k: pts[k].line)
            p, f = pts[i], self.frame
            raise RndfError([Issue(self.rndf.path, p.line, f"{p.id} {p.lat} {p.lon}",
                                   f"waypoint {p.id} is {dist[i] / 1000:.0f} km from the map's centre "
                                   f"({f.lat0:.6f}, {f.lon0:.6f}); a map holds points within "
                                   f"{MAX_MAP_RADIUS_M / 1000:.0f} km of it ({len(far)} point(s) farther)")])

    def _successor(self, e: Exit) -> Successor:
        s_from = self.lanes[e.start.lane].s_of(e.start)
        target = self.lanes.get(e.end.lane)
        s_to = target.s_of(e.end) if target is not None else 0.0
        return Successor(e, e.end.lane, s_from, s_to)

    def successors(self, lane_id: LaneId, after_s: float = -np.inf) -> list[Successor]:
        """Exits of a lane, in order along it, optionally only those at or beyond `after_s`."""
        out = [x for x in self._out.get(LaneId(*lane_id), []) if x.s_from >= after_s - 1e-6]
        return sorted(out, key=lambda x: (x.s_from, x.lane))

    def zone_exits(self, zone: int) -> list[Exit]:
        z = next((z for z in self.rndf.zones if z.id == zone), None)
        return list(z.perimeter.exits) if z and z.perimeter else []

    def nearest_lane(self, point_en: ArrayLike) -> tuple[LaneId, Projection]:
        """The lane whose centreline passes closest to `point_en`."""
        if not self.lanes:
            raise ValueError(f"{self.rndf.path} has no lanes")
        best = min(((lid, g.project(point_en)) for lid, g in self.lanes.items()),
                   key=lambda x: x[1].distance)
        return best

    def lane_latlon(self, lane_id: LaneId, spacing: float = 1.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Centreline of a lane as (lat, lon) arrays, points `spacing` m apart."""
        en = self.lanes[LaneId(*lane_id)].sample(spacing)
        return self.frame.to_latlon(en[:, 0], en[:, 1])

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(min, max) east/north of every point and centreline, m."""
        pts = [g.curve.points for g in self.lanes.values()]
        pts += [np.atleast_2d(p) for p in self.points_en.values()]
        allp = np.vstack(pts) if pts else np.zeros((1, 2))
        return allp.min(axis=0), allp.max(axis=0)
