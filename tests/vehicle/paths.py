"""Known breadcrumb trails for the vehicle tests: a straight lead-in onto a circular curve."""

from __future__ import annotations

import math

import numpy as np

from hal.vehicle.protocol import WireBreadcrumbs
from modules.roadnet.ltp import LocalTangentPlane

ORIGIN = (29.446, -98.607)  # the SwRI site-visit course
FRAME = LocalTangentPlane(*ORIGIN)
RADIUS = 30.0


def curve_xy(lead: float = 20.0, arc_deg: float = 150.0, spacing: float = 1.0) -> np.ndarray:
    """Northward from (0, -lead) to (0, 0), then a right-hand curve of RADIUS about (RADIUS, 0)."""
    straight = [(0.0, y) for y in np.arange(-lead, 0.0, spacing)]
    th = np.arange(0.0, math.radians(arc_deg) + 1e-9, spacing / RADIUS)
    arc = [(RADIUS - RADIUS * math.cos(t), RADIUS * math.sin(t)) for t in th]
    return np.array(straight + arc)


def distance_to_curve(x: float, y: float, lead: float = 20.0) -> float:
    """Exact distance from the ideal geometry (not the 1 m polyline) of curve_xy()."""
    if y < 0.0 and x < RADIUS:
        return abs(x) if y >= -lead else math.hypot(x, y + lead)
    return abs(math.hypot(x - RADIUS, y) - RADIUS)


def crumbs(xy: np.ndarray, speed: float, path_id: int = 1) -> WireBreadcrumbs:
    lat, lon = FRAME.to_latlon(xy[:, 0], xy[:, 1])
    return WireBreadcrumbs(stamp=0, latitude=lat, longitude=lon, speed_limit=np.full(len(xy), speed),
                           lane_width=3.6, segment_id=1, lane_id=1, path_id=path_id)
