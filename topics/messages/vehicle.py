"""Vehicle state, route knowledge and breadcrumbs (thesis 5.1, 5.2.2, 9, Appendix C)."""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field

from topics.messages.base import ArrayF64, Message


class PhysicalState(Message):
    """DEXTER's Physical State Observer output: world pose and ego-motion at `stamp`.

    World frame (Appendix C): latitude/longitude in degrees, heading 0 = north, clockwise +.
    """

    SCHEMA: ClassVar[str] = "dex.PhysicalState"
    latitude: float = Field(ge=-90.0, le=90.0, description="deg")
    longitude: float = Field(ge=-180.0, le=180.0, description="deg")
    altitude: float = Field(default=0.0, description="m")
    heading: float = Field(description="deg, 0 = north, clockwise positive")
    speed: float = Field(default=0.0, description="m/s, forward positive")
    yaw_rate: float = Field(default=0.0, description="deg/s, clockwise positive")
    acceleration: float = Field(default=0.0, description="m/s^2, forward")
    pitch: float = Field(default=0.0, description="deg, nose up positive")
    roll: float = Field(default=0.0, description="deg, right side down positive")
    steering: float = Field(default=0.0, description="front wheel angle, deg, right positive")
    gps_ok: bool = Field(default=True, description="False during a GPS dropout (dead reckoning)")


class Breadcrumbs(Message):
    """The path sent to the Vehicle Controller (thesis 5.2.2): points about 1 m apart."""

    SCHEMA: ClassVar[str] = "dex.Breadcrumbs"
    sequence: int = Field(default=0, ge=0)
    latitude: ArrayF64 = Field(description="deg")
    longitude: ArrayF64 = Field(description="deg")
    speed_limit: ArrayF64 = Field(description="m/s per point")
    lane_width: float = Field(default=3.6, gt=0.0, description="m")
    segment_id: int = 0
    lane_id: int = 0


class RouteLocalization(Message):
    """Where the Route Observer places DEXTER on the RNDF (thesis 5.1)."""

    SCHEMA: ClassVar[str] = "dex.RouteLocalization"
    segment_id: int = 0
    lane_id: int = 0
    waypoint_id: int = Field(default=0, description="last waypoint passed")
    distance_along: float = Field(default=0.0, description="m along the lane from its first waypoint")
    lateral_offset: float = Field(default=0.0, description="m from the map centreline, + right")
    on_route: bool = True
    in_intersection: bool = False


class RoutePlan(Message):
    """The Route Planner's sequence of RNDF lanes to the next checkpoint (thesis 5.1)."""

    SCHEMA: ClassVar[str] = "dex.RoutePlan"
    lanes: list[str] = Field(default_factory=list, description="'segment.lane' ids in order")
    waypoints: list[str] = Field(default_factory=list, description="'s.l.w' ids in order")
    next_checkpoint: int = 0


class ObservationLane(Message):
    """The lane the Lane Observer must describe now, with its a priori map (thesis 9.1)."""

    SCHEMA: ClassVar[str] = "dex.ObservationLane"
    segment_id: int = 0
    lane_id: int = 0
    lane_width: float = Field(default=3.6, gt=0.0, description="m")
    num_lanes: int = Field(default=1, ge=1)
    current_lane: int = Field(default=1, ge=1)
    latitude: ArrayF64 = Field(description="map centreline, deg")
    longitude: ArrayF64 = Field(description="map centreline, deg")
    speed_limit: ArrayF64 = Field(description="m/s per point")
