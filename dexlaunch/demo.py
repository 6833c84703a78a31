"""Demo modules for manifests/demo.yaml: a vehicle driving a circle, a lane detector that sees
its lane, and a tracker that fuses the detector into a centreline.

They exercise the runtime the way the real stack will (thesis 5.1, 5.2): typed outputs,
latest-value inputs with timeouts (a stale input lowers confidence instead of raising), 10 Hz
steps. The cores are pure functions; the nodes only bind them to topics.
"""

from __future__ import annotations

import math

from pydantic import Field

from topics.messages import (
    LineFit,
    LinePosition,
    LineReport,
    PhysicalState,
    TrackerConfidence,
    TrackerOutput,
)
from topics.runtime import FiniteParams, Module

EARTH_M_PER_DEG = 111_320.0


# ---- pure cores -------------------------------------------------------------------------------
def circle_pose(t_s: float, speed: float, radius: float, lat0: float, lon0: float
                ) -> tuple[float, float, float, float]:
    """(lat, lon, heading deg, yaw rate deg/s) of a vehicle driving a clockwise circle."""
    omega = speed / radius
    ang = omega * t_s
    east, north = radius * (1 - math.cos(ang)), radius * math.sin(ang)
    lat = lat0 + north / EARTH_M_PER_DEG
    lon = lon0 + east / (EARTH_M_PER_DEG * math.cos(math.radians(lat0)))
    return lat, lon, math.degrees(ang) % 360.0, math.degrees(omega)


def lane_lines(yaw_rate_dps: float, speed: float, lane_width: float, wobble: float
               ) -> list[LineFit]:
    """Left and right lines of a lane curving with the vehicle: curvature = yaw rate / speed."""
    kappa = math.radians(yaw_rate_dps) / speed if speed > 0.1 else 0.0
    a = kappa / 2.0  # x = a y^2 + b y + c bends right for a clockwise turn
    half = lane_width / 2.0
    return [LineFit(a=a, b=0.0, c=c + wobble, confidence=0.9, valid_length=25.0, position=pos,
                    source="demo_detector")
            for c, pos in ((-half, LinePosition.LEFT), (half, LinePosition.RIGHT))]


def centerline(fits: list[LineFit]) -> tuple[LineFit | None, TrackerConfidence]:
    left = [f for f in fits if f.c < 0]
    right = [f for f in fits if f.c >= 0]
    if not left or not right:
        return None, TrackerConfidence.LOW if fits else TrackerConfidence.NONE
    lf, rf = left[-1], right[0]
    mid = LineFit(a=(lf.a + rf.a) / 2, b=(lf.b + rf.b) / 2, c=(lf.c + rf.c) / 2,
                  confidence=min(lf.confidence, rf.confidence),
                  valid_length=min(lf.valid_length, rf.valid_length), source="demo_tracker")
    return mid, TrackerConfidence.HIGH if mid.confidence > 0.7 else TrackerConfidence.MODERATE


# ---- nodes ------------------------------------------------------------------------------------
class VehicleParams(FiniteParams):
    model_config = {"extra": "forbid"}
    rate_hz: float = Field(default=50.0, gt=0)
    speed: float = Field(default=5.0, ge=0, description="m/s")
    radius: float = Field(default=60.0, gt=0, description="m")
    lat0: float = Field(default=41.5025, ge=-90, le=90)
    lon0: float = Field(default=-81.6084, ge=-180, le=180)


class DemoVehicle(Module):
    """A synthetic Physical State Observer: publishes dex/vehicle/state."""

    Params = VehicleParams

    async def setup(self) -> None:
        self.out = self.output("dex/vehicle/state")
        self.t0 = self.clock.now_ns()
        self.every(1.0 / self.params.rate_hz, self.step)

    def step(self) -> None:
        p = self.params
        now = self.clock.now_ns()
        lat, lon, hdg, yaw = circle_pose((now - self.t0) / 1e9, p.speed, p.radius, p.lat0, p.lon0)
        self.out.put(PhysicalState(stamp=now, source=self.name, latitude=lat, longitude=lon,
                                   heading=hdg, speed=p.speed, yaw_rate=yaw))


class DetectorParams(FiniteParams):
    model_config = {"extra": "forbid"}
    rate_hz: float = Field(default=10.0, gt=0)
    lane_width: float = Field(default=3.6, gt=0)
    wobble: float = Field(default=0.1, ge=0, description="m of lateral noise amplitude")


class DemoDetector(Module):
    """A road detector stand-in: lane lines from the vehicle's motion, on dex/detect/demo/lines."""

    Params = DetectorParams

    async def setup(self) -> None:
        self.vehicle = self.input("dex/vehicle/state")
        self.out = self.output("dex/detect/demo/lines")
        self.n = 0
        self.every(1.0 / self.params.rate_hz, self.step)

    def step(self) -> None:
        self.n += 1
        st = self.vehicle.get()
        fits = [] if st is None else lane_lines(st.yaw_rate, st.speed, self.params.lane_width,
                                                self.params.wobble * math.sin(self.n / 7.0))
        self.out.put(LineReport(stamp=st.stamp if st else self.clock.now_ns(), source=self.name,
                                camera="demo", fits=fits))


class TrackerParams(FiniteParams):
    model_config = {"extra": "forbid"}
    rate_hz: float = Field(default=10.0, gt=0)


class DemoTracker(Module):
    """A Road Tracker stand-in: the centreline of the demo detector's lines."""

    Params = TrackerParams

    async def setup(self) -> None:
        self.lines = self.input("dex/detect/demo/lines")
        self.out = self.output("dex/tracker/output")
        self.every(1.0 / self.params.rate_hz, self.step)

    def step(self) -> None:
        rep = self.lines.get()
        mid, conf = centerline(rep.fits if rep else [])
        self.out.put(TrackerOutput(stamp=rep.stamp if rep else self.clock.now_ns(),
                                   source=self.name, centerline=mid, confidence=conf,
                                   tracked_lines=rep.fits if rep else []))
