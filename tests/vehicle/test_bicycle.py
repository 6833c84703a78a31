"""The bicycle model, pure pursuit and the controller core in lockstep simulated time."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from hal.sim.bicycle import BicycleState, VehicleParams, step
from hal.sim.vehicle_controller import ControllerCore, GpsErrorModel, GpsErrorParams, start_state
from tests.vehicle.paths import FRAME, crumbs, curve_xy, distance_to_curve

VP = VehicleParams()


def _core(gps: GpsErrorParams | None = None, speed: float = 5.0, seed: int = 0) -> ControllerCore:
    lat, lon = FRAME.to_latlon(0.0, -20.0)
    model = GpsErrorModel(gps or GpsErrorParams(), np.random.default_rng(seed))
    return ControllerCore(FRAME, start_state(FRAME, float(lat), float(lon), 0.0, speed), model)


def test_constant_steer_drives_the_bicycle_circle() -> None:
    delta = math.radians(10.0)
    s = BicycleState(speed=5.0, steer=delta)
    pts = []
    for _ in range(2000):
        s = step(s, VP, 0.01, delta, 0.0)
        pts.append((s.x, s.y))
    r = VP.wheelbase / math.tan(delta)
    centre = np.array([r, 0.0])  # turning right from heading north at the origin
    assert np.abs(np.linalg.norm(np.array(pts) - centre, axis=1) - r).max() < 1e-6
    assert s.yaw_rate == pytest.approx(5.0 / r, rel=1e-9)


def test_limits_steer_rate_steer_angle_and_acceleration() -> None:
    s = BicycleState(speed=10.0)
    s1 = step(s, VP, 0.1, math.radians(80), 50.0)
    assert s1.steer == pytest.approx(VP.max_steer_rate * 0.1)
    assert s1.speed == pytest.approx(10.0 + VP.max_accel * 0.1)
    for _ in range(50):
        s1 = step(s1, VP, 0.1, math.radians(80), -50.0)
    assert s1.steer == pytest.approx(VP.max_steer) and s1.speed == 0.0  # stopped, not reversing
    assert step(s1, VP, 0.1, 0.0, -5.0).speed == 0.0


def test_follows_a_30m_radius_curve_within_10cm_at_5mps() -> None:
    core = _core()
    xy = curve_xy()
    trail = crumbs(xy, 5.0)
    errors, speeds = [], []
    for k in range(1, 2400):  # 24 s; the trail is resent at 10 Hz as the VBIL would
        t = k * 0.01
        if k % 10 == 1:
            core.on_breadcrumbs(trail, t)
        core.advance(t)
        s = core.state
        if s.y > 0.0 and core.track is not None and core.track.remaining > 8.0:  # on the curve
            errors.append(distance_to_curve(s.x, s.y))
            speeds.append(s.speed)
    assert len(errors) > 800  # most of the 78 m curve was driven
    assert max(errors) < 0.10
    assert np.mean(speeds) == pytest.approx(5.0, abs=0.05)
    # At the end of the trail it stops on the last breadcrumb.
    assert core.state.speed == 0.0
    assert math.hypot(core.state.x - xy[-1, 0], core.state.y - xy[-1, 1]) < 0.5


def test_brakes_to_a_stop_when_breadcrumbs_stop() -> None:
    core = _core()
    trail = crumbs(curve_xy(), 5.0)
    speed_at, t = {}, 0.0
    for k in range(1, 600):
        t = k * 0.01
        if k % 10 == 1 and t < 2.0:  # the last trail arrives at t = 1.91
            core.on_breadcrumbs(trail, t)
        core.advance(t)
        speed_at[k] = core.state.speed
    last = 1.91
    assert speed_at[int((last + 0.45) * 100)] == pytest.approx(5.0, abs=0.1)  # not before the timeout
    stop_by = last + core.cfg.timeout_s + 5.0 / core.cfg.timeout_brake + 0.05
    assert speed_at[int(stop_by * 100)] == 0.0
    assert speed_at[int((last + core.cfg.timeout_s + 0.5) * 100)] < 5.0 - 0.4 * core.cfg.timeout_brake
    assert core.timed_out


def test_without_gps_error_the_state_is_the_true_pose() -> None:
    core = _core()
    core.advance(0.5)
    st = core.physical_state(123)
    lat, lon = core.true_latlon()
    assert (st.latitude, st.longitude) == (lat, lon) and st.gps_ok and st.stamp == 123
    assert st.speed == core.state.speed  # 5 m/s, coasting: no trail yet means braking
    assert st.heading == pytest.approx(math.degrees(core.state.heading) % 360)


def test_gps_error_model_is_seeded_and_has_its_statistics() -> None:
    p = GpsErrorParams(noise=0.5, bias_walk=0.1, dropout_rate=0.2, dropout_mean_s=1.0)

    def run(seed: int) -> tuple[np.ndarray, np.ndarray]:
        m = GpsErrorModel(p, np.random.default_rng(seed))
        errs, oks = [], []
        for _ in range(20000):  # 400 s at 50 Hz
            m.advance(0.02)
            e, _dh, ok = m.sample()
            errs.append(e)
            oks.append(ok)
        return np.array(errs), np.array(oks)

    a, ok_a = run(1)
    b, ok_b = run(1)
    c, _ = run(2)
    assert np.array_equal(a, b) and np.array_equal(ok_a, ok_b)
    assert not np.array_equal(a, c)
    # White noise: successive fixes differ by sqrt(2) * noise (the bias barely moves in 20 ms).
    both = ok_a[1:] & ok_a[:-1]
    d = np.diff(a, axis=0)[both]
    assert np.std(d) == pytest.approx(math.sqrt(2) * 0.5, rel=0.1)
    # Dropouts: about rate * mean / (1 + rate * mean) of the time is without a fix.
    frac = 1.0 - ok_a.mean()
    assert 0.05 < frac < 0.35
    lost = ~ok_a[1:] & ~ok_a[:-1]
    assert np.all(np.diff(a, axis=0)[lost].std(axis=0) < 0.1)  # no white noise while dead reckoning


def test_slows_down_before_a_lower_speed_limit() -> None:
    core = _core(speed=8.0)
    xy = np.stack([np.zeros(101), np.arange(-20.0, 81.0)], axis=1)  # straight north
    limits = np.where(xy[:, 1] < 30.0, 8.0, 3.0)
    trail = replace(crumbs(xy, 1.0), speed_limit=limits)
    seen: list[tuple[float, float]] = []
    for k in range(1, 1500):
        t = k * 0.01
        if k % 10 == 1:
            core.on_breadcrumbs(trail, t)
        core.advance(t)
        seen.append((core.state.y, core.state.speed))
    at_limit = [v for y, v in seen if 30.0 <= y < 40.0]
    assert at_limit and max(at_limit) <= 3.0 + 0.05  # already slow where the limit starts
    early = [v for y, v in seen if y < 15.0]
    assert min(early) > 7.9  # and it did not brake early: 8 -> 3 m/s at 2.5 m/s^2 takes 11 m
