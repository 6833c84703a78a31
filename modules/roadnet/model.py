"""The parsed contents of an RNDF and an MDF (DARPA Route Network Definition File and Mission
Data File, the files of thesis 9.1 that "specify the connectivity of roads and lanes").

Plain frozen-ish dataclasses: ids are `Wid` triples (segment or zone, lane or spot, point),
positions are WGS84 degrees, widths are the file's feet. Geometry lives in `graph`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

from modules.roadnet.errors import Issue

FEET = 0.3048  # metres per foot (lane_width and spot_width are in feet)
MPH = 0.44704  # m/s per mile per hour (MDF speed limits)


class Wid(NamedTuple):
    """A waypoint id `x.y.z`: segment (or zone), lane (0 for a perimeter, or spot), point."""

    a: int
    b: int
    c: int

    def __str__(self) -> str:
        return f"{self.a}.{self.b}.{self.c}"

    @property
    def lane(self) -> LaneId:
        return LaneId(self.a, self.b)


class LaneId(NamedTuple):
    """A lane id `segment.lane` (or `zone.spot`, or `zone.0` for a perimeter)."""

    a: int
    b: int

    def __str__(self) -> str:
        return f"{self.a}.{self.b}"


@dataclass(slots=True)  # slots: a big RNDF has a million of these
class Waypoint:
    id: Wid
    lat: float
    lon: float
    line: int = 0


@dataclass
class Checkpoint:
    waypoint: Wid
    number: int
    line: int = 0


@dataclass
class Exit:
    """A legal transition from one waypoint (or perimeter point) to another."""

    start: Wid
    end: Wid
    line: int = 0


@dataclass
class Lane:
    id: LaneId
    num_waypoints: int
    width_ft: float | None = None
    left_boundary: str | None = None
    right_boundary: str | None = None
    waypoints: list[Waypoint] = field(default_factory=list)
    checkpoints: list[Checkpoint] = field(default_factory=list)
    stops: list[Wid] = field(default_factory=list)
    exits: list[Exit] = field(default_factory=list)
    line: int = 0
    num_waypoints_line: int = 0
    unreadable: int = 0  # point lines that were errors (already reported)
    stop_lines: list[int] = field(default_factory=list)

    @property
    def width_m(self) -> float | None:
        return None if self.width_ft is None else self.width_ft * FEET


@dataclass
class Segment:
    id: int
    num_lanes: int
    name: str = ""
    lanes: list[Lane] = field(default_factory=list)
    line: int = 0
    num_lanes_line: int = 0


@dataclass
class Perimeter:
    id: LaneId  # zone.0
    num_points: int
    points: list[Waypoint] = field(default_factory=list)
    exits: list[Exit] = field(default_factory=list)
    line: int = 0
    num_points_line: int = 0
    unreadable: int = 0


@dataclass
class Spot:
    id: LaneId
    width_ft: float | None = None
    points: list[Waypoint] = field(default_factory=list)
    checkpoints: list[Checkpoint] = field(default_factory=list)
    line: int = 0
    unreadable: int = 0


@dataclass
class Zone:
    id: int
    num_spots: int
    name: str = ""
    perimeter: Perimeter | None = None
    spots: list[Spot] = field(default_factory=list)
    line: int = 0
    num_spots_line: int = 0


@dataclass
class Rndf:
    """A whole route network, with the warnings the parser accepted."""

    path: str
    name: str
    num_segments: int
    num_zones: int
    format_version: str = ""
    creation_date: str = ""
    segments: list[Segment] = field(default_factory=list)
    zones: list[Zone] = field(default_factory=list)
    warnings: list[Issue] = field(default_factory=list)
    header_lines: dict[str, int] = field(default_factory=dict)  # keyword -> line number

    @property
    def lanes(self) -> list[Lane]:
        return [lane for seg in self.segments for lane in seg.lanes]

    @property
    def exits(self) -> list[Exit]:
        lane_exits = [e for lane in self.lanes for e in lane.exits]
        zone_exits = [e for z in self.zones if z.perimeter for e in z.perimeter.exits]
        return lane_exits + zone_exits

    @property
    def checkpoints(self) -> list[Checkpoint]:
        lane_cps = [c for lane in self.lanes for c in lane.checkpoints]
        return lane_cps + [c for z in self.zones for s in z.spots for c in s.checkpoints]

    @property
    def stops(self) -> list[Wid]:
        return [w for lane in self.lanes for w in lane.stops]

    @property
    def spots(self) -> list[Spot]:
        return [s for z in self.zones for s in z.spots]

    def points(self) -> dict[Wid, Waypoint]:
        """Every addressable point: lane waypoints, perimeter points and spot points."""
        out: dict[Wid, Waypoint] = {w.id: w for lane in self.lanes for w in lane.waypoints}
        for z in self.zones:
            if z.perimeter:
                out.update((p.id, p) for p in z.perimeter.points)
            for s in z.spots:
                out.update((p.id, p) for p in s.points)
        return out

    def lane(self, lane_id: LaneId) -> Lane:
        for lane in self.lanes:
            if lane.id == lane_id:
                return lane
        raise KeyError(f"no lane {lane_id} in {self.path}")

    def checkpoint_waypoints(self) -> dict[int, Wid]:
        return {c.number: c.waypoint for c in self.checkpoints}

    def counts(self) -> dict[str, int]:
        """The counts of `dexlaunch rndf info` (exits include zone exits)."""
        return {
            "segments": len(self.segments),
            "zones": len(self.zones),
            "lanes": len(self.lanes),
            "waypoints": sum(len(lane.waypoints) for lane in self.lanes),
            "exits": len(self.exits),
            "checkpoints": len(self.checkpoints),
            "stops": len(self.stops),
            "spots": len(self.spots),
        }


@dataclass
class SpeedLimit:
    """MDF speed limit of a segment or zone, in miles per hour as in the file."""

    id: int
    min_mph: float
    max_mph: float
    line: int = 0

    @property
    def max_mps(self) -> float:
        return self.max_mph * MPH

    @property
    def min_mps(self) -> float:
        return self.min_mph * MPH


@dataclass
class Mdf:
    path: str
    name: str
    rndf_name: str
    format_version: str = ""
    creation_date: str = ""
    checkpoints: list[int] = field(default_factory=list)
    checkpoint_lines: list[int] = field(default_factory=list)
    speed_limits: list[SpeedLimit] = field(default_factory=list)
    warnings: list[Issue] = field(default_factory=list)
    header_lines: dict[str, int] = field(default_factory=dict)  # keyword -> its line (as Rndf's)
