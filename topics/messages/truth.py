"""Ground truth from the simulator. No module may read these; only evaluation does."""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field

from topics.messages.base import Message
from topics.messages.lines import LineFit


class TruePose(Message):
    """The simulated vehicle's true pose in the world's metric frame and in lat/lon."""

    SCHEMA: ClassVar[str] = "dex.TruePose"
    x: float = Field(description="world east, m")
    y: float = Field(description="world north, m")
    heading: float = Field(description="deg, 0 = north, clockwise positive")
    latitude: float
    longitude: float
    speed: float = 0.0
    yaw_rate: float = 0.0
    lateral_error: float = Field(default=0.0, description="m from the true lane centre, + right")
    lane_width: float = 3.6


class TrueLanes(Message):
    """The true lane lines around the vehicle, in its true local frame."""

    SCHEMA: ClassVar[str] = "dex.TrueLanes"
    lines: list[LineFit] = Field(default_factory=list)
    centerline: LineFit | None = None
    lane_width: float = 3.6
    segment_id: int = 0
    lane_id: int = 0
