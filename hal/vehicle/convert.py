"""Bus messages <-> wire messages of the vehicle link (topics.messages.Breadcrumbs and
PhysicalState, thesis 5.2.2 and Appendix C). The only place the two meet."""

from __future__ import annotations

import numpy as np

from hal.vehicle.protocol import WireBreadcrumbs, WireState
from topics.messages import Breadcrumbs, PhysicalState


def breadcrumbs_to_wire(msg: Breadcrumbs) -> WireBreadcrumbs:
    return WireBreadcrumbs(
        stamp=msg.stamp, latitude=np.asarray(msg.latitude, float), longitude=np.asarray(msg.longitude, float),
        speed_limit=np.asarray(msg.speed_limit, float), lane_width=msg.lane_width,
        segment_id=msg.segment_id, lane_id=msg.lane_id, path_id=msg.sequence,
    )


def breadcrumbs_from_wire(w: WireBreadcrumbs, source: str = "") -> Breadcrumbs:
    return Breadcrumbs(
        stamp=w.stamp, source=source, sequence=w.path_id, latitude=w.latitude, longitude=w.longitude,
        speed_limit=w.speed_limit, lane_width=w.lane_width, segment_id=w.segment_id, lane_id=w.lane_id,
    )


def state_to_wire(msg: PhysicalState) -> WireState:
    return WireState(
        stamp=msg.stamp, latitude=msg.latitude, longitude=msg.longitude, heading=msg.heading,
        speed=msg.speed, yaw_rate=msg.yaw_rate, acceleration=msg.acceleration, altitude=msg.altitude,
        pitch=msg.pitch, roll=msg.roll, steering=msg.steering, gps_ok=msg.gps_ok,
    )


def wrap_heading(deg: float) -> float:
    """Degrees into [0, 360). `%` alone is not enough: a tiny negative angle such as -1e-300
    gives 360.0, because -1e-300 + 360 rounds to 360."""
    h = deg % 360.0
    return 0.0 if h >= 360.0 else h


def state_from_wire(w: WireState, source: str = "") -> PhysicalState:
    return PhysicalState(
        stamp=w.stamp, source=source, latitude=w.latitude, longitude=w.longitude, heading=wrap_heading(w.heading),
        speed=w.speed, yaw_rate=w.yaw_rate, acceleration=w.acceleration, altitude=w.altitude,
        pitch=w.pitch, roll=w.roll, steering=w.steering, gps_ok=w.gps_ok,
    )
