"""The simulated Vehicle Controller: the far end of the UDP vehicle link (thesis 5.1, 5.2.2).

It receives breadcrumb trails over UDP, follows them with pure pursuit and speed control on a
kinematic bicycle model of DEXTER (`hal.sim.bicycle`), and sends the physical state back at
50 Hz through a GPS error model, as DEXTER's Physical State Observer did. With no breadcrumbs
for `timeout_s` it brakes to a stop.

Three layers:
- `GpsErrorModel`, `ControllerCore`: pure, lockstep, simulated time (tests drive them);
- `VehicleControllerProcess`: the core on a real UDP socket and the wall clock
  (`python -m hal.sim.vehicle_controller --help`);
- `SimVehicleController`: the same as a bus Module that also publishes the true pose
  (topics.messages.TruePose on dex/truth/pose).
World frame lat/lon; metres in the roadnet's local tangent plane about `origin`.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import logging
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Protocol

import numpy as np
from pydantic import ConfigDict, Field, ValidationError, model_validator

from hal.sim.bicycle import (
    BicycleState,
    Path,
    PursuitParams,
    Track,
    VehicleParams,
    brake_to_stop,
    pure_pursuit,
    step,
)
from hal.vehicle.checks import (
    MAX_START_SPEED,
    AddrField,
    Heading,
    Lat,
    Lon,
    SendAddrField,
    addr_arg,
    bind_failed,
    numbers_arg,
)
from hal.vehicle.convert import wrap_heading
from hal.vehicle.link import Addr, Link, Received, parse_addr
from hal.vehicle.protocol import MsgType, WireBreadcrumbs, WireState, encode_state
from hal.vehicle.signals import stop_event
from modules.roadnet.ltp import LocalTangentPlane
from topics.argtypes import number
from topics.messages import TruePose
from topics.runtime import FiniteParams, Module

log = logging.getLogger("hal.vehicle")


# -- GPS error ------------------------------------------------------------------------------
class GpsErrorParams(FiniteParams):
    """Position error of the reported state: a random-walk bias, white noise and dropouts.
    Finite and bounded: a negative mean made numpy's exponential raise in the run loop, and a
    huge noise gave NaN positions the protocol forbids."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # m/sqrt(s): the bias's random walk (GPS multipath, atmosphere)
    bias_walk: float = Field(0.0, ge=0.0, le=100.0)
    noise: float = Field(0.0, ge=0.0, le=1000.0)  # m, white noise of each fix (1 sigma per axis)
    heading_noise: float = Field(0.0, ge=0.0, le=180.0)  # deg, 1 sigma
    dropout_rate: float = Field(0.0, ge=0.0, le=100.0)  # dropouts started per second
    dropout_mean_s: float = Field(2.0, ge=0.0, le=3600.0)  # mean dropout length, s (exponential)
    dropout_drift: float = Field(0.3, ge=0.0, le=100.0)  # m/sqrt(s): dead-reckoning drift while the fix is lost


class GpsErrorModel:
    """Seeded error process (numpy Generator); `advance` by dt, then `sample` a fix error."""

    def __init__(self, params: GpsErrorParams, rng: np.random.Generator) -> None:
        self.p, self.rng = params, rng
        self.bias = np.zeros(2)
        self.dropout_left = 0.0

    @property
    def ok(self) -> bool:
        return self.dropout_left <= 0.0

    def advance(self, dt: float) -> None:
        p = self.p
        if self.ok and p.dropout_rate > 0 and self.rng.random() < p.dropout_rate * dt:
            self.dropout_left = float(self.rng.exponential(p.dropout_mean_s))
        walk = p.bias_walk if self.ok else math.hypot(p.bias_walk, p.dropout_drift)
        if walk > 0:
            self.bias = self.bias + self.rng.normal(0.0, walk * math.sqrt(dt), 2)
        if not self.ok:
            self.dropout_left -= dt

    def sample(self) -> tuple[np.ndarray, float, bool]:
        """(east/north error m, heading error deg, gps_ok) of one reported state."""
        noise = self.rng.normal(0.0, self.p.noise, 2) if self.p.noise > 0 and self.ok else np.zeros(2)
        dh = float(self.rng.normal(0.0, self.p.heading_noise)) if self.p.heading_noise > 0 else 0.0
        return self.bias + noise, dh, self.ok


class GpsSource(Protocol):
    """What the core needs of a GPS error model (GpsErrorModel, or a scenario's own)."""

    @property
    def ok(self) -> bool: ...

    def advance(self, dt: float) -> None: ...

    def sample(self) -> tuple[np.ndarray, float, bool]: ...


# -- the lockstep core ----------------------------------------------------------------------
@dataclass(frozen=True)
class ControllerConfig:
    timeout_s: float = 0.5  # no breadcrumbs for this long -> brake to a stop
    timeout_brake: float = 3.0  # m/s^2 used for that stop
    physics_dt: float = 0.01  # s, the model's integration step
    # DEXTER steered by its GPS: breadcrumbs are laid out in the frame of the pose it last
    # reported, so they are followed shifted by that fix's error (thesis 9.2, Figure 28).
    steer_on_gps: bool = True


class ControllerCore:
    """Breadcrumbs in, physical state out, on simulated time passed in by the caller."""

    def __init__(self, frame: LocalTangentPlane, start: BicycleState, gps: GpsSource,
                 vehicle: VehicleParams | None = None, pursuit: PursuitParams | None = None,
                 config: ControllerConfig | None = None) -> None:
        self.frame, self.state, self.gps = frame, start, gps
        self.vp, self.pp = vehicle or VehicleParams(), pursuit or PursuitParams()
        self.cfg = config or ControllerConfig()
        self.path: Path | None = None
        self.crumbs: WireBreadcrumbs | None = None
        self.track: Track | None = None
        self.last_crumbs_s = -math.inf
        self.time_s = 0.0
        self._s_hint: float | None = None
        self.fix_error = np.zeros(2)  # believed - true east/north of the last reported state

    @property
    def timed_out(self) -> bool:
        return self.time_s - self.last_crumbs_s > self.cfg.timeout_s

    def on_breadcrumbs(self, crumbs: WireBreadcrumbs, now_s: float) -> None:
        en = self.frame.to_en(crumbs.latitude, crumbs.longitude).reshape(-1, 2)
        if self.cfg.steer_on_gps:
            en = en - self.fix_error
        if len(en) < 2:
            return  # one point is no path to follow; it still counts as received, not as live
        self.path, self.crumbs, self.last_crumbs_s = Path(en, crumbs.speed_limit), crumbs, now_s
        self._s_hint = None  # a new trail: search all of it once, then follow along

    def advance(self, until_s: float) -> None:
        """Integrate to `until_s` in steps of at most `physics_dt`."""
        while self.time_s < until_s - 1e-12:
            dt = min(self.cfg.physics_dt, until_s - self.time_s)
            self._step(dt)

    def _step(self, dt: float) -> None:
        steer, accel = self.state.steer, 0.0
        if self.path is not None:
            steer, accel, self.track = pure_pursuit(self.state, self.path, self.vp, self.pp, self._s_hint)
            self._s_hint = self.track.s
        if self.path is None or self.timed_out:
            accel = brake_to_stop(self.state, self.vp, self.cfg.timeout_brake)
        self.state = step(self.state, self.vp, dt, steer, accel)
        self.gps.advance(dt)
        self.time_s += dt

    def physical_state(self, stamp_ns: int) -> WireState:
        """What the Physical State Observer reports now: the pose through the GPS error."""
        err, dh, ok = self.gps.sample()
        self.fix_error = np.asarray(err, dtype=float).reshape(2)
        s = self.state
        lat, lon = self.frame.to_latlon(s.x + err[0], s.y + err[1])
        return WireState(
            stamp=stamp_ns, latitude=float(lat), longitude=float(lon),
            heading=wrap_heading(math.degrees(s.heading) + dh), speed=s.speed,
            yaw_rate=math.degrees(s.yaw_rate), acceleration=s.accel,
            steering=math.degrees(s.steer), gps_ok=ok,
        )

    def true_latlon(self) -> tuple[float, float]:
        lat, lon = self.frame.to_latlon(self.state.x, self.state.y)
        return float(lat), float(lon)


def start_state(frame: LocalTangentPlane, lat: float, lon: float, heading_deg: float,
                speed: float = 0.0) -> BicycleState:
    en = frame.to_en(lat, lon)
    return BicycleState(float(en[0]), float(en[1]), math.radians(heading_deg), speed)


# -- parameters shared by the process and the Module ----------------------------------------
#: The local plane holds only points near its origin (modules.roadnet.ltp): a start farther
#: than this is refused.
MAX_START_DISTANCE_M = 100_000.0


class SimVehicleParams(FiniteParams):
    model_config = ConfigDict(extra="forbid")

    listen: AddrField = Field("127.0.0.1:0", description="host:port this controller receives breadcrumbs on (0: a free port)")
    send_to: SendAddrField = Field(description="host:port the physical state is sent to (the bridge)")
    peers: list[AddrField] = Field(default_factory=list, description="host:port accepted senders (0: any port); default: send_to")
    origin: tuple[Lat, Lon] = Field(description="lat, lon of the local tangent plane")
    start: tuple[Lat, Lon, Heading] = Field(description="lat, lon, heading deg of the start pose")
    start_speed: float = Field(0.0, ge=0.0, le=MAX_START_SPEED)
    state_hz: float = Field(50.0, gt=0.0, le=1000.0)
    timeout_s: float = Field(0.5, gt=0.0)
    timeout_brake: float = Field(3.0, gt=0.0)
    gps: GpsErrorParams = Field(default_factory=GpsErrorParams)
    seed: int = Field(0, ge=0)




    @model_validator(mode="after")
    def _start_near_origin(self) -> SimVehicleParams:
        d = float(LocalTangentPlane(*self.origin).distance_m(self.start[0], self.start[1]))
        if d > MAX_START_DISTANCE_M:
            raise ValueError(f"start is {d / 1000:.0f} km from origin; at most {MAX_START_DISTANCE_M / 1000:.0f} km")
        return self


def build_core(p: SimVehicleParams) -> ControllerCore:
    frame = LocalTangentPlane(*p.origin)
    gps = GpsErrorModel(p.gps, np.random.default_rng(p.seed))
    return ControllerCore(frame, start_state(frame, *p.start, speed=p.start_speed), gps,
                          config=ControllerConfig(timeout_s=p.timeout_s, timeout_brake=p.timeout_brake))


# -- the core on a socket and the wall clock ------------------------------------------------
class VehicleControllerProcess:
    """Runs a ControllerCore against wall time: UDP breadcrumbs in, UDP state out at state_hz."""

    def __init__(self, params: SimVehicleParams) -> None:
        self.params = params
        self.core = build_core(params)
        send_to = parse_addr(params.send_to)
        peers: list[Addr] = [parse_addr(a) for a in params.peers] or [send_to]
        self.link = Link(parse_addr(params.listen), send_to, peers, [MsgType.BREADCRUMBS], self._on_crumbs)
        self._t0 = 0.0
        self.unsendable = 0  # states the protocol forbids (a number out of range): never sent
        self.on_tick: list[Callable[[ControllerCore], None]] = []  # after each state sent

    def _now_s(self) -> float:
        return time.monotonic() - self._t0

    def _on_crumbs(self, got: Received) -> None:
        now = self._now_s()
        self.core.advance(now)  # the trail takes effect at its arrival time
        self.core.on_breadcrumbs(got.message, now)

    async def open(self) -> Addr:
        self._t0 = time.monotonic()
        return await self.link.open()

    async def run(self, stop: asyncio.Event) -> None:
        period = 1.0 / self.params.state_hz
        nxt = time.monotonic()
        while not stop.is_set():
            self.core.advance(self._now_s())
            state = self.core.physical_state(time.time_ns())
            try:
                self.link.send_encoded(partial(encode_state, state))
            except ValueError:
                self.unsendable += 1
            for fn in self.on_tick:
                fn(self.core)
            nxt += period
            delay = nxt - time.monotonic()
            if delay < 0:
                nxt, delay = time.monotonic(), 0.0
            try:
                async with asyncio.timeout(delay):
                    await stop.wait()
            except TimeoutError:
                pass

    def close(self) -> None:
        self.link.close()


# -- the bus Module -------------------------------------------------------------------------
class SimVehicleController(Module):
    """The simulated controller as a Module: publishes TruePose on dex/truth/pose."""

    Params = SimVehicleParams

    async def setup(self) -> None:
        stop = asyncio.Event()
        self._halt = stop  # first: teardown runs even if setup fails below
        self.proc = VehicleControllerProcess(self.params)
        try:
            await self.proc.open()
        except OSError as exc:
            bind_failed(log, self.name, self.params.listen, exc)
        self.truth = self.output("dex/truth/pose")

        def publish(core: ControllerCore) -> None:
            s = core.state
            lat, lon = core.true_latlon()
            width = core.crumbs.lane_width if core.crumbs else 3.6
            self.truth.put(TruePose(
                stamp=self.clock.now_ns(), source=self.name, x=s.x, y=s.y,
                heading=wrap_heading(math.degrees(s.heading)), latitude=lat, longitude=lon, speed=s.speed,
                yaw_rate=math.degrees(s.yaw_rate),
                lateral_error=core.track.lateral if core.track else 0.0, lane_width=width))

        self.proc.on_tick.append(publish)
        self.spawn(self.proc.run(stop))
        self.every(1.0, self._report)

    def _report(self) -> None:
        self.message = (self.proc.link.stats.summary()
                        + (f", unsendable {self.proc.unsendable}" if self.proc.unsendable else ""))

    async def teardown(self) -> None:
        if hasattr(self, "_halt"):  # setup may have stopped before it (ScenarioVehicle's loading)
            self._halt.set()
        if hasattr(self, "proc"):
            self.proc.close()


# -- command line ---------------------------------------------------------------------------
_LAT, _LON, _HEADING = ("LAT", -90.0, 90.0), ("LON", -180.0, 180.0), ("HEADING", -360.0, 360.0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m hal.sim.vehicle_controller",
        description="Simulated DEXTER vehicle controller: follows UDP breadcrumbs on a bicycle model "
                    "and sends the physical state back at 50 Hz. Prints one JSON line when ready "
                    "({\"listening\": [host, port]}) and one with its link counters when stopped "
                    "(SIGINT/SIGTERM).")
    ap.add_argument("--listen", default="127.0.0.1:0", type=addr_arg(),
                    help="host:port for breadcrumbs (default 127.0.0.1:0, a free port)")
    ap.add_argument("--send-to", required=True, type=addr_arg(send=True), help="host:port the physical state goes to")
    ap.add_argument("--peer", action="append", default=[], type=addr_arg(),
                    help="accepted sender host:port, port 0 = any (repeatable; default --send-to)")
    ap.add_argument("--origin", required=True, type=numbers_arg(_LAT, _LON), help="LAT,LON of the local plane")
    ap.add_argument("--start", required=True, type=numbers_arg(_LAT, _LON, _HEADING),
                    help="LAT,LON,HEADING_DEG start pose, within 100 km of --origin")
    ap.add_argument("--start-speed", type=number(0.0, MAX_START_SPEED), default=0.0,
                    help=f"m/s at the start, 0..{MAX_START_SPEED:g}")
    ap.add_argument("--timeout", type=number(0.001, 3600.0), default=0.5,
                    help="s without breadcrumbs before braking (0.5)")
    ap.add_argument("--gps", default="{}", help='GPS error JSON, e.g. {"noise": 0.3, "bias_walk": 0.05}')
    ap.add_argument("--seed", type=int, default=0, help="seed of the GPS error model, >= 0")
    args = ap.parse_args(argv)
    try:
        gps = json.loads(args.gps)
    except ValueError as exc:
        print(f"vehicle_controller: --gps is not JSON: {exc}", file=sys.stderr)
        return 2
    try:
        params = SimVehicleParams(listen=args.listen, send_to=args.send_to, peers=args.peer, origin=args.origin,
                                  start=args.start, start_speed=args.start_speed, timeout_s=args.timeout,
                                  gps=gps, seed=args.seed)
        proc = VehicleControllerProcess(params)
    except ValidationError as exc:  # one line per refused value, naming it
        for err in exc.errors():
            loc = ".".join(str(x) for x in err["loc"])  # empty for a check of the whole model
            said = f"{loc}: {err['msg']} (got {err['input']!r})" if loc else err["msg"]
            print(f"vehicle_controller: {said}", file=sys.stderr)
        return 2
    return asyncio.run(_serve(proc))


async def _serve(proc: VehicleControllerProcess) -> int:
    stop = stop_event()
    try:
        host, port = await proc.open()
    except OSError as exc:
        print(f"vehicle_controller: cannot bind {proc.params.listen}: {exc.strerror}", file=sys.stderr)
        return 1
    print(json.dumps({"listening": [host, port]}), flush=True)
    try:
        await proc.run(stop)
    finally:
        proc.close()
        print(json.dumps({"stats": proc.link.stats.as_dict(), "unsendable": proc.unsendable}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
