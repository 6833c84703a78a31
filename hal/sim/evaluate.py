"""Scoring a run against ground truth (thesis 10.4, Figure 28): the lateral error of the driven
path from the true lane centre, in lane widths over time, and the share of time the car stayed
in its lane: |error| < half a lane minus half DEXTER's width (DEXTER is about 2 m wide).

Pure: poses in (topics.messages.TruePose, placed by latitude/longitude), a `Score` out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from hal.sim.world import RoutePath, World
from topics.messages import TruePose

VEHICLE_WIDTH = 2.0  # m, DEXTER
SEARCH_BACK, SEARCH_AHEAD = 10.0, 40.0  # m around the last progress along the route
OFF_ROUTE_M = 50.0  # median distance from the route beyond which a run is another course's


@dataclass
class Score:
    """Figures of one run; `t`, `error`, `lane_width` are per pose."""

    samples: int
    duration_s: float
    distance_m: float
    fraction_in_lane: float
    mean_abs_error_m: float
    rms_error_m: float
    max_abs_error_m: float
    mean_abs_error_lanes: float
    threshold_lanes: float  # median of (w/2 - vehicle/2) / w
    first_exit_s: float | None
    t: NDArray[np.float64]
    error: NDArray[np.float64]  # m, + right of the true lane centre
    lane_width: NDArray[np.float64]

    def summary(self) -> dict:
        d = asdict(self)
        for k in ("t", "error", "lane_width"):
            d.pop(k)
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in d.items()}

    @property
    def error_lanes(self) -> NDArray[np.float64]:
        return self.error / self.lane_width


def track_route(route: RoutePath, en: NDArray[np.float64], s0: float = 0.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(s along, lateral + right) of each point, searched near the previous progress (from
    `s0`) so a route that loops or crosses itself is followed in order.

    Only the segments that start within the search window are measured (the whole route when
    none does): an 80 s drive at 50 Hz took 0.5 s of the world node's event loop measuring all
    2000 segments for each pose, long enough on a loaded machine to stop its heartbeat."""
    pts = route.curve.points
    a, b = pts[:-1], pts[1:]
    ab = b - a
    seg_len = np.maximum(np.linalg.norm(ab, axis=1), 1e-12)
    s_a = route.curve.s[:-1]  # ascending
    out_s = np.empty(len(en))
    out_l = np.empty(len(en))
    hint = s0
    for k, q in enumerate(en):
        lo = int(np.searchsorted(s_a, hint - SEARCH_BACK, "left"))
        hi = int(np.searchsorted(s_a, hint + SEARCH_AHEAD, "right"))
        if lo >= hi:
            lo, hi = 0, len(s_a)
        aw, abw, lw = a[lo:hi], ab[lo:hi], seg_len[lo:hi]
        t = np.clip(np.einsum("ij,ij->i", q - aw, abw) / lw**2, 0.0, 1.0)
        foot = aw + t[:, None] * abw
        d2 = np.einsum("ij,ij->i", foot - q, foot - q)
        j = int(np.argmin(d2))
        i = lo + j
        u = ab[i] / seg_len[i]
        rel = q - foot[j]
        out_s[k] = s_a[i] + t[j] * seg_len[i]
        out_l[k] = u[1] * rel[0] - u[0] * rel[1]
        hint = out_s[k]
    return out_s, out_l


def _pose_en(world: World, poses: Sequence[TruePose]) -> NDArray[np.float64]:
    lat = np.array([p.latitude for p in poses])
    lon = np.array([p.longitude for p in poses])
    return world.frame.to_en(lat, lon).reshape(-1, 2)


def median_route_distance(world: World, poses: Sequence[TruePose], most: int = 500) -> float:
    """Median distance (m) from the poses to the nearest point of the true route: about the
    lateral error for a run of this route, hundreds of metres or more for a run of another
    course, whose scores would be meaningless. Up to `most` poses, evenly spread, are measured."""
    en = _pose_en(world, poses[:: max(1, math.ceil(len(poses) / most))])
    # Points 0.25 m apart (up to 15 m across a join between lanes): near enough to the line's
    # distance to tell a run of this route from one tens of metres away.
    pts = world.route.curve.points
    return float(np.median([np.sqrt(((pts - q) ** 2).sum(axis=1).min()) for q in en]))


def score_poses(world: World, poses: Sequence[TruePose], vehicle_width: float = VEHICLE_WIDTH) -> Score:
    """Score poses (any order; sorted by stamp) against the world's true route."""
    if not poses:
        raise ValueError("no poses to score (is dex/truth/pose in the log?)")
    poses = sorted(poses, key=lambda p: p.stamp)
    en = _pose_en(world, poses)
    t = (np.array([p.stamp for p in poses], dtype=np.int64) - poses[0].stamp) / 1e9
    s, err = track_route(world.route, en, world.scenario.start.s)
    width = np.interp(s, world.route.curve.s, world.route.widths)
    limit = width / 2 - vehicle_width / 2
    inside = np.abs(err) < limit
    dt = np.diff(t, append=t[-1] + (np.median(np.diff(t)) if len(t) > 1 else 0.0))
    total = float(dt.sum())
    frac = float((dt * inside).sum() / total) if total > 0 else float(inside.mean())
    out = np.flatnonzero(~inside)
    dist = float(np.linalg.norm(np.diff(en, axis=0), axis=1).sum()) if len(en) > 1 else 0.0
    return Score(
        samples=len(poses), duration_s=float(t[-1]), distance_m=dist, fraction_in_lane=frac,
        mean_abs_error_m=float(np.mean(np.abs(err))), rms_error_m=float(np.sqrt(np.mean(err**2))),
        max_abs_error_m=float(np.max(np.abs(err))), mean_abs_error_lanes=float(np.mean(np.abs(err) / width)),
        threshold_lanes=float(np.median(limit / width)),
        first_exit_s=float(t[out[0]]) if len(out) else None, t=t, error=err, lane_width=width,
    )
