"""Every message model of the bus (DESIGN.md "Messages")."""

from topics.messages.base import ArrayF32, ArrayF64, ArrayU8, ArrayU16, Message, array_type
from topics.messages.lines import (
    LaneDescription,
    LineFit,
    LineKind,
    LinePosition,
    LineReport,
    RoadContext,
    TrackerConfidence,
    TrackerOutput,
)
from topics.messages.sensors import CHANNELS, CameraFrame, LidarScan, PixelEncoding, RangeFlag
from topics.messages.system import (
    Clock,
    LaunchCommand,
    LaunchControl,
    LogCommand,
    LogControl,
    ModuleState,
    ModuleStatus,
)
from topics.messages.truth import TrueLanes, TruePose
from topics.messages.vehicle import (
    Breadcrumbs,
    ObservationLane,
    PhysicalState,
    RouteLocalization,
    RoutePlan,
)

ALL_MESSAGES: tuple[type[Message], ...] = (
    LineReport, RoadContext, TrackerOutput, LaneDescription, PhysicalState, RouteLocalization,
    RoutePlan, ObservationLane, Breadcrumbs, CameraFrame, LidarScan, ModuleStatus, Clock,
    LogControl, LaunchControl, TruePose, TrueLanes,
)
BY_SCHEMA: dict[str, type[Message]] = {m.SCHEMA: m for m in ALL_MESSAGES}

__all__ = [
    "ALL_MESSAGES", "BY_SCHEMA", "CHANNELS", "ArrayF32", "ArrayF64", "ArrayU8", "ArrayU16",
    "Breadcrumbs", "CameraFrame", "Clock", "LaneDescription", "LaunchCommand", "LaunchControl",
    "LidarScan", "LineFit", "LineKind", "LinePosition", "LineReport", "LogCommand", "LogControl",
    "Message", "ModuleState", "ModuleStatus", "ObservationLane", "PhysicalState", "PixelEncoding",
    "RangeFlag", "RoadContext", "RoutePlan", "RouteLocalization", "TrackerConfidence",
    "TrackerOutput", "TrueLanes", "TruePose", "array_type",
]
