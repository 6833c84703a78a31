"""Line fits and what is built from them: the common format of thesis section 6.

Fits are `x = a*y**2 + b*y + c` in the local frame (thesis Appendix C): metres, origin at the
vehicle's IMU, +y forward, +x to the right.
"""

from __future__ import annotations

from enum import StrEnum
from typing import ClassVar

from pydantic import BaseModel, ConfigDict, Field

from topics.messages.base import ArrayF64, Message

#: A lane narrower or wider than this is no road (DARPA lanes were 3-5 m; the sim's widest 7 m).
MIN_LANE_WIDTH_M, MAX_LANE_WIDTH_M = 1.0, 20.0
MAX_LANES = 16  # lanes of one direction


class LinePosition(StrEnum):
    """Which line of the road a fit is (thesis 8.3, line identification)."""

    LEFT_CURB = "left_curb"
    LEFT = "left"
    UNKNOWN = "unknown"
    RIGHT = "right"
    RIGHT_CURB = "right_curb"


class LineKind(StrEnum):
    """What a detector believes it saw (our addition to the thesis's format)."""

    PAINT = "paint"
    CURB = "curb"
    ROAD_EDGE = "road_edge"
    EDGE = "edge"


class LineFit(BaseModel):
    """One candidate lane line, thesis section 6: fit, confidence 0..1 and valid length.

    Every number is finite: a NaN or infinite fit from a peer is malformed (dropped and
    counted), not a line that silently empties a detector's search.
    """

    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)

    a: float = Field(description="x = a*y^2 + b*y + c; a in 1/m")
    b: float = Field(description="slope dx/dy at y=0, dimensionless")
    c: float = Field(description="lateral offset at y=0, m (+ right)")
    confidence: float = Field(ge=0.0, le=1.0, description="detector's confidence, 0..1")
    valid_length: float = Field(ge=0.0, description="distance ahead the fit holds, m")
    start: float = Field(default=0.0, description="nearest y the fit was measured at, m")
    position: LinePosition = LinePosition.UNKNOWN
    source: str = Field(default="", description="detector (or merged sources, '+'-joined)")
    kind: LineKind | None = None


class LineReport(Message):
    """All candidate lines one detector found in one frame or scan (thesis section 6)."""

    SCHEMA: ClassVar[str] = "dex.LineReport"
    camera: str = Field(default="", description="camera or lidar id the lines came from")
    fits: list[LineFit] = Field(default_factory=list)


class RoadContext(Message):
    """Road knowledge the Road Tracker publishes for the detectors (thesis 8, 8.4)."""

    SCHEMA: ClassVar[str] = "dex.RoadContext"
    model_config = ConfigDict(allow_inf_nan=False)

    predicted_lines: list[LineFit] = Field(default_factory=list)
    straight: bool = Field(default=False, description="road ahead is straight enough for 1st-order fits")
    # Bounds of a road, not of a message: the detectors size their searches by these, and a
    # lane of 1e-6 m made one frame of Color Roadbed take 3 GB.
    lane_width: float = Field(default=3.6, ge=MIN_LANE_WIDTH_M, le=MAX_LANE_WIDTH_M, description="m")
    num_lanes: int = Field(default=1, ge=1, le=MAX_LANES)
    current_lane: int = Field(default=1, ge=1, description="1 = leftmost lane of the direction")
    centerline: LineFit | None = Field(default=None, description="last centreline of the whole system")


class TrackerConfidence(StrEnum):
    NONE = "none"
    LOW = "low"
    MODERATE = "moderate"
    HIGH = "high"


class TrackerOutput(Message):
    """The Road Tracker's result (thesis 8.4): a centreline and how sure it is."""

    SCHEMA: ClassVar[str] = "dex.TrackerOutput"
    centerline: LineFit | None = None
    confidence: TrackerConfidence = TrackerConfidence.NONE
    left: LineFit | None = None
    right: LineFit | None = None
    lane_width: float = Field(default=3.6, gt=0.0, description="m")
    tracked_lines: list[LineFit] = Field(default_factory=list, description="the detailed report")


class LaneDescription(Message):
    """The Lane Observer's output (thesis 5.2.2, 9): points about 1 m apart.

    Arrays are parallel, one entry per point.
    """

    SCHEMA: ClassVar[str] = "dex.LaneDescription"
    latitude: ArrayF64 = Field(description="deg")
    longitude: ArrayF64 = Field(description="deg")
    x: ArrayF64 = Field(description="local frame at `stamp`, m (+ right)")
    y: ArrayF64 = Field(description="local frame at `stamp`, m (+ forward)")
    speed_limit: ArrayF64 = Field(description="m/s per point")
    confidence: float = Field(ge=0.0, le=1.0)
    lane_width: float = Field(gt=0.0, description="m")
    segment_id: int = 0
    lane_id: int = 0
    from_sensors: bool = Field(default=False, description="False when driving on the map alone")
