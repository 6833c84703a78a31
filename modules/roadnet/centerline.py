"""Lane centrelines: smooth curves through RNDF waypoints (thesis 9.1: "The points can be
interpolated between ... to generate sequences of GPS coordinates which DEXTER can drive along").

A centripetal Catmull-Rom spline (alpha = 0.5) passes through every waypoint, is C1, and unlike
the uniform form never loops or overshoots between unevenly spaced waypoints. It is densely
evaluated, then resampled by arc length. All in local east/north metres (`ltp`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Evaluation density of the dense curve, points per metre of chord (at least 8 per span).
_DENSITY = 4.0
#: Most points of one lane's dense curve beyond the 8 per span: 4 per metre for a lane up to
#: 50 km; a longer one is evaluated more coarsely, so far-apart waypoints cannot exhaust memory.
MAX_LANE_POINTS = 200_000


def catmull_rom(points: ArrayLike, density: float = _DENSITY) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Dense centripetal Catmull-Rom curve through (N, 2) `points`, and the index in it of
    each input point (so a lane that crosses itself still knows where its waypoints are).
    `density` points per metre of chord, fewer if the lane would have more than
    `MAX_LANE_POINTS` (plus the 8 per span every span keeps).

    The ends are extended by reflection (p[-1] = 2 p[0] - p[1]), so a lane starts and ends
    along the direction of its first and last chords. Repeated points share one index.
    """
    p = np.asarray(points, float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) == 0:
        raise ValueError(f"points must be (N, 2) with N >= 1, got {p.shape}")
    keep = np.r_[True, np.any(np.abs(np.diff(p, axis=0)) > 1e-9, axis=1)]
    owner = np.cumsum(keep) - 1  # input point -> kept point
    q = p[keep]
    if len(q) == 1:
        return q.copy(), np.zeros(len(p), dtype=np.intp)
    ext = np.vstack([2 * q[0] - q[1], q, 2 * q[-1] - q[-2]])
    chords = np.linalg.norm(np.diff(q, axis=0), axis=1)
    density = min(density, MAX_LANE_POINTS / max(float(chords.sum()), 1e-9))
    out = [q[:1]]
    knots = [0]
    for i in range(1, len(ext) - 2):
        p0, p1, p2, p3 = ext[i - 1], ext[i], ext[i + 1], ext[i + 2]
        n = max(8, int(np.ceil(chords[i - 1] * density)))
        # With only two points the reflected ends make the span a straight segment.
        out.append(_span(p0, p1, p2, p3, n)[1:])
        knots.append(knots[-1] + n)
    return np.vstack(out), np.asarray(knots, dtype=np.intp)[owner]


def _span(p0: NDArray, p1: NDArray, p2: NDArray, p3: NDArray, n: int) -> NDArray[np.float64]:
    """Barry-Goldman evaluation of one centripetal span from p1 to p2, n + 1 points."""
    def knot(a: NDArray, b: NDArray) -> float:
        return max(float(np.linalg.norm(b - a)) ** 0.5, 1e-6)

    t0, t1 = 0.0, knot(p0, p1)
    t2 = t1 + knot(p1, p2)
    t3 = t2 + knot(p2, p3)
    t = np.linspace(t1, t2, n + 1)[:, None]
    a1 = ((t1 - t) * p0 + (t - t0) * p1) / (t1 - t0)
    a2 = ((t2 - t) * p1 + (t - t1) * p2) / (t2 - t1)
    a3 = ((t3 - t) * p2 + (t - t2) * p3) / (t3 - t2)
    b1 = ((t2 - t) * a1 + (t - t0) * a2) / (t2 - t0)
    b2 = ((t3 - t) * a2 + (t - t1) * a3) / (t3 - t1)
    return ((t2 - t) * b1 + (t - t1) * b2) / (t2 - t1)


@dataclass(frozen=True)
class Projection:
    """Where a point falls on a polyline."""

    s: float  # distance along, m
    lateral: float  # signed offset, m, + to the right of the direction of travel
    point: NDArray[np.float64]  # foot of the perpendicular, (2,)
    heading: float  # direction of travel there, deg, 0 = north, clockwise +
    distance: float  # |lateral|, or the distance to an end point beyond the ends


class Polyline:
    """A curve as points with cumulative arc length; the workhorse of lane geometry."""

    def __init__(self, points: ArrayLike) -> None:
        p = np.asarray(points, float)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) < 1:
            raise ValueError(f"a polyline needs (N, 2) points, got {p.shape}")
        self.points = p
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        self.s = np.r_[0.0, np.cumsum(seg)]

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def at(self, s: ArrayLike) -> NDArray[np.float64]:
        """Points at distances `s` along (clipped to the ends)."""
        s_a = np.clip(np.asarray(s, float), 0.0, self.length)
        return np.stack([np.interp(s_a, self.s, self.points[:, 0]),
                         np.interp(s_a, self.s, self.points[:, 1])], axis=-1)

    def heading_at(self, s: float) -> float:
        """Direction of travel at `s`, deg, 0 = north (+y), clockwise +."""
        if len(self.points) < 2:
            return 0.0
        i = int(np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.points) - 2))
        d = self.points[i + 1] - self.points[i]
        return float(np.degrees(np.arctan2(d[0], d[1])) % 360.0)

    def resample(self, spacing: float = 1.0) -> NDArray[np.float64]:
        """Points every `spacing` metres of arc, both ends included (the last gap is shorter)."""
        if spacing <= 0:
            raise ValueError(f"spacing must be positive, got {spacing}")
        s = np.arange(0.0, self.length, spacing)
        if len(s) == 0 or self.length - s[-1] > 1e-9:
            s = np.r_[s, self.length]
        return self.at(s)

    def project(self, point: ArrayLike) -> Projection:
        """The nearest point of the polyline to `point` (east, north)."""
        q = np.asarray(point, float)
        if len(self.points) == 1:
            d = float(np.linalg.norm(q - self.points[0]))
            return Projection(0.0, 0.0, self.points[0].copy(), 0.0, d)
        a, b = self.points[:-1], self.points[1:]
        ab = b - a
        L2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
        t = np.clip(np.einsum("ij,ij->i", q - a, ab) / L2, 0.0, 1.0)
        foot = a + t[:, None] * ab
        dist = np.linalg.norm(foot - q, axis=1)
        i = int(np.argmin(dist))
        d = ab[i] / np.sqrt(L2[i])
        rel = q - foot[i]
        lateral = float(d[1] * rel[0] - d[0] * rel[1])  # + when the point is right of travel
        s = float(self.s[i] + t[i] * np.sqrt(L2[i]))
        heading = float(np.degrees(np.arctan2(d[0], d[1])) % 360.0)
        return Projection(s, lateral, foot[i], heading, float(dist[i]))
