"""Kinematic bicycle model of DEXTER and the path-following laws of its Vehicle Controller
(thesis 5.1: the Vehicle Controller "converts paths ... into a set of steering and throttle
commands"; 5.2.2: it drives the breadcrumb trail it receives over UDP).

Pure: state in, state out; no clock, no sockets. Frame: local east/north metres of a tangent
plane (`modules.roadnet.ltp`), the reference point is the rear axle centre, heading in radians
clockwise from north (Appendix C), steering angle positive to the right.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class VehicleParams:
    """DEXTER-like limits (a Ford-sized vehicle)."""

    wheelbase: float = 2.9  # m
    max_steer: float = math.radians(30.0)  # front wheel angle, rad
    max_steer_rate: float = math.radians(60.0)  # rad/s, the steering actuator's slew
    max_accel: float = 2.0  # m/s^2
    max_brake: float = 6.0  # m/s^2 (a positive number)
    max_speed: float = 15.0  # m/s


@dataclass(frozen=True)
class BicycleState:
    x: float = 0.0  # east, m (rear axle)
    y: float = 0.0  # north, m
    heading: float = 0.0  # rad, 0 = north, clockwise +
    speed: float = 0.0  # m/s, >= 0 (no reverse)
    steer: float = 0.0  # rad, + right
    accel: float = 0.0  # m/s^2 applied during the last step
    yaw_rate: float = 0.0  # rad/s, clockwise +


def step(s: BicycleState, p: VehicleParams, dt: float, steer_cmd: float, accel_cmd: float) -> BicycleState:
    """Advance `dt` seconds: steering slews toward `steer_cmd`, speed follows `accel_cmd`.

    The pose is integrated exactly along the arc of the step's mean curvature, so the model is
    accurate at the 100 Hz the simulator runs (and still sane at 10 Hz).
    """
    if dt <= 0:
        return s
    target = float(np.clip(steer_cmd, -p.max_steer, p.max_steer))
    slew = p.max_steer_rate * dt
    steer = s.steer + float(np.clip(target - s.steer, -slew, slew))
    accel = float(np.clip(accel_cmd, -p.max_brake, p.max_accel))
    v1 = float(np.clip(s.speed + accel * dt, 0.0, p.max_speed))
    if s.speed + accel * dt < 0.0 and accel < 0.0:  # stopping inside the step
        accel = -s.speed / dt
    dist = 0.5 * (s.speed + v1) * dt
    kappa = math.tan(0.5 * (s.steer + steer)) / p.wheelbase  # 1/m, + turning right
    dh = kappa * dist
    if abs(dh) < 1e-9:
        dx, dy = dist * math.sin(s.heading), dist * math.cos(s.heading)
    else:  # chord of the arc
        chord = 2.0 * math.sin(dh / 2.0) / kappa
        mid = s.heading + dh / 2.0
        dx, dy = chord * math.sin(mid), chord * math.cos(mid)
    heading = (s.heading + dh) % (2 * math.pi)
    return BicycleState(s.x + dx, s.y + dy, heading, v1, steer, accel, dh / dt)


@dataclass(frozen=True)
class PursuitParams:
    lookahead_time: float = 0.8  # s: lookahead distance = speed * this, clipped below
    lookahead_min: float = 3.0  # m
    lookahead_max: float = 15.0  # m
    speed_gain: float = 1.5  # 1/s, speed error -> acceleration
    comfort_brake: float = 2.5  # m/s^2, for slowing ahead of lower limits and the path's end
    search_back: float = 5.0  # m before the last progress where the nearest point may be
    search_ahead: float = 30.0  # m after it


@dataclass(frozen=True)
class Track:
    """Where the vehicle is on a path."""

    s: float  # distance along the path of the nearest point, m
    lateral: float  # m, + vehicle right of the path
    goal: NDArray[np.float64]  # the pursuit goal point (east, north)
    remaining: float  # m from the nearest point to the path's end


class Path:
    """A breadcrumb trail in local metres, with its cumulative length and speed limits."""

    def __init__(self, xy: NDArray[np.float64], speed_limit: NDArray[np.float64]) -> None:
        if len(xy) < 2 or len(xy) != len(speed_limit):
            raise ValueError("a path needs >= 2 points and one speed limit per point")
        self.xy = np.asarray(xy, float)
        self.speed = np.asarray(speed_limit, float)
        self.s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(self.xy, axis=0), axis=1))]

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def at(self, s: float) -> NDArray[np.float64]:
        """Point at distance `s`, extrapolated along the last chord beyond the end."""
        if s <= self.length:
            return np.array([np.interp(s, self.s, self.xy[:, 0]), np.interp(s, self.s, self.xy[:, 1])])
        d = self.xy[-1] - self.xy[-2]
        return self.xy[-1] + d / max(np.linalg.norm(d), 1e-9) * (s - self.length)

    def nearest(self, x: float, y: float, s_hint: float | None, pp: PursuitParams) -> tuple[float, float]:
        """(s, lateral) of the nearest point, searched near `s_hint` so a trail that crosses
        itself is followed in order."""
        a, b = self.xy[:-1], self.xy[1:]
        ok = np.ones(len(a), bool)
        if s_hint is not None:
            ok = (self.s[1:] >= s_hint - pp.search_back) & (self.s[:-1] <= s_hint + pp.search_ahead)
            if not ok.any():
                ok[:] = True
        ab = b - a
        L2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
        q = np.array([x, y])
        t = np.clip(np.einsum("ij,ij->i", q - a, ab) / L2, 0.0, 1.0)
        foot = a + t[:, None] * ab
        d2 = np.where(ok, np.einsum("ij,ij->i", foot - q, foot - q), np.inf)
        i = int(np.argmin(d2))
        u = ab[i] / math.sqrt(L2[i])
        rel = q - foot[i]
        return float(self.s[i] + t[i] * math.sqrt(L2[i])), float(u[1] * rel[0] - u[0] * rel[1])

    def speed_command(self, s: float, v: float, pp: PursuitParams) -> float:
        """Acceleration that holds the speed limit here, meets every lower limit ahead and
        stops on the last point.

        Cruise is a P law on the limit. Each limit ahead (and the stop at the end) caps the
        speed at sqrt(v_i^2 + 2 b d_i); once that cap is below the current speed, the
        constant deceleration (v_i^2 - v^2) / 2 d_i that lands exactly on it is applied, so a
        stop does not overshoot as a P law alone would.
        """
        ahead = self.s > s + 1e-3
        d = np.r_[self.s[ahead] - s, max(self.length - s, 0.0)]
        v_i = np.r_[self.speed[ahead], 0.0]
        here = float(np.interp(s, self.s, self.speed))
        accel = pp.speed_gain * (here - v)
        cap = np.sqrt(v_i**2 + 2.0 * pp.comfort_brake * d)
        if v > cap.min() - 1e-9 or v > here:
            with np.errstate(divide="ignore", invalid="ignore"):
                need = np.where(d > 1e-3, (v_i**2 - v**2) / (2.0 * d), -np.inf)
            binding = cap <= v + 1e-9
            if binding.any():
                accel = min(accel, float(need[binding].min()))
        if d[-1] <= 1e-3:  # at (or past) the end of the trail
            accel = -np.inf
        return accel


def pure_pursuit(state: BicycleState, path: Path, vp: VehicleParams, pp: PursuitParams,
                 s_hint: float | None = None) -> tuple[float, float, Track]:
    """(steer_cmd rad, accel_cmd m/s^2, track) that follow `path` from `state`.

    Rear-axle pure pursuit: steer onto the circle through the goal point a lookahead distance
    ahead along the path. On a circle it has no steady-state error; its error is at changes
    of curvature and grows with the lookahead.
    """
    s, lateral = path.nearest(state.x, state.y, s_hint, pp)
    ld = float(np.clip(state.speed * pp.lookahead_time, pp.lookahead_min, pp.lookahead_max))
    goal = path.at(s + ld)
    dx, dy = goal[0] - state.x, goal[1] - state.y
    dist = max(math.hypot(dx, dy), 1e-6)
    alpha = math.atan2(dx, dy) - state.heading  # goal bearing relative to heading, + right
    steer = math.atan2(2.0 * vp.wheelbase * math.sin(alpha), dist)
    accel = max(path.speed_command(s, state.speed, pp), -vp.max_brake)
    return steer, accel, Track(s, lateral, goal, path.length - s)


def brake_to_stop(state: BicycleState, vp: VehicleParams, decel: float) -> float:
    """Acceleration command that stops the vehicle at `decel` (never beyond the brake limit)."""
    return -min(decel, vp.max_brake) if state.speed > 0 else 0.0


def with_pose(state: BicycleState, x: float, y: float, heading: float) -> BicycleState:
    return replace(state, x=x, y=y, heading=heading)
