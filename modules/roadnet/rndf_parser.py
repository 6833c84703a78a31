"""RNDF parser: DARPA Route Network Definition File (thesis 9.1: "The RNDF specifies the
connectivity of roads and lanes on the course and also provides a rough set of waypoints").

Recursive descent over comment-free lines (`lexer`). Structure errors are collected, the parser
resynchronises at the next block keyword, and `validate` checks counts and references after.
`load_rndf` raises `RndfError` with every error; warnings stay on `Rndf.warnings`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from modules.roadnet.errors import IssueLog, RndfError
from modules.roadnet.lexer import (
    Line,
    Progress,
    is_decimal,
    is_lane_id,
    is_whole,
    is_wid,
    last_line,
    lines,
)
from modules.roadnet.model import (
    Checkpoint,
    Exit,
    Lane,
    LaneId,
    Perimeter,
    Rndf,
    Segment,
    Spot,
    Waypoint,
    Wid,
    Zone,
)
from modules.roadnet.validate import validate


class _Bad(ValueError):
    """A line that cannot be read; the message is the reason."""


class _BadHead(_Bad):
    """The opening line of a block cannot be read: the whole block is skipped."""


T = TypeVar("T")


def _head(fn: Callable[[], T]) -> T:
    try:
        return fn()
    except _Bad as exc:
        raise _BadHead(str(exc)) from None


def _args(line: Line, n: int) -> tuple[str, ...]:
    got = len(line.tokens) - 1
    if got != n:
        raise _Bad(f"{line.keyword} takes {n} value{'s' if n != 1 else ''}, found {got}")
    return line.tokens[1:]


def _int(token: str, what: str) -> int:
    """Ids and counts: ASCII digits (int() would also take `1_0`, `+3` and full-width digits)."""
    if not is_whole(token):
        raise _Bad(f"{what} must be a whole number, not {token!r}")
    value = int(token)
    if value < 0:
        raise _Bad(f"{what} must not be negative, not {value}")
    return value


def _float(token: str, what: str) -> float:
    """Latitudes, longitudes and widths: a plain ASCII decimal (float() would take `2_9.4`)."""
    if not is_decimal(token):
        if token.lower().lstrip("+-") in ("inf", "infinity", "nan"):
            raise _Bad(f"{what} must be finite, not {token!r}")
        raise _Bad(f"{what} must be a number, not {token!r}")
    value = float(token)
    if not math.isfinite(value):  # 1e999
        raise _Bad(f"{what} must be finite, not {token!r}")
    return value


def _width(token: str, what: str) -> float:
    """A lane or spot width (feet): a positive number."""
    value = _float(token, what)
    if value <= 0:
        raise _Bad(f"{what} must be positive (feet), not {token!r}")
    return value


def _wid(token: str) -> Wid:
    if not is_wid(token):
        raise _Bad(f"{token!r} is not a waypoint id x.y.z")
    a, b, c = map(int, token.split("."))
    return Wid(a, b, c)


def _lane_id(token: str) -> LaneId:
    if not is_lane_id(token):
        raise _Bad(f"{token!r} is not an id x.y")
    a, b = (int(t) for t in token.split("."))
    return LaneId(a, b)


def _point(line: Line) -> Waypoint:
    if len(line.tokens) != 3:
        raise _Bad(f"a waypoint line is 'id latitude longitude', found {len(line.tokens)} values")
    wid = _wid(line.tokens[0])
    lat = _float(line.tokens[1], "latitude")
    lon = _float(line.tokens[2], "longitude")
    if not -90.0 <= lat <= 90.0:
        raise _Bad(f"latitude {lat} is outside -90..90")
    if not -180.0 <= lon <= 180.0:
        raise _Bad(f"longitude {lon} is outside -180..180")
    return Waypoint(wid, lat, lon, line.number)


def _counted(owner: Lane | Perimeter | Spot, line: Line) -> Waypoint:
    """A point line; an unreadable one is counted so the block's count check stays quiet."""
    try:
        return _point(line)
    except _Bad:
        owner.unreadable += 1
        raise


Handler = Callable[[Line], None]
_TOP = {"segment", "zone", "end_file"}


class _Parser:
    def __init__(self, text: str, path: str, progress: Progress | None = None) -> None:
        self.log = IssueLog(path)
        # Lines are read as the parser needs them, one ahead, not all first: a million-waypoint
        # file would otherwise hold every line as an object on top of the parsed model.
        self.lines = lines(text, self.log, progress)
        self.ahead: Line | None = next(self.lines, None)
        self.last_line = last_line(text)

    # -- cursor ---------------------------------------------------------------------------
    def _peek(self) -> Line | None:
        return self.ahead

    def _advance(self) -> None:
        self.ahead = next(self.lines, None)

    def _run(self, line: Line, fn: Handler) -> None:
        try:
            fn(line)
        except _Bad as exc:
            self.log.error(line.number, line.text, str(exc))

    def _block(
        self,
        what: str,
        end: str,
        handlers: dict[str, Handler],
        outer: set[str],
        point: Handler | None = None,
    ) -> int:
        """Dispatch lines until `end`; returns the line of `end` (0 if it is missing)."""
        while (line := self._peek()) is not None:
            kw = line.keyword
            if kw == end:
                self._advance()
                if len(line.tokens) > 1:
                    self.log.error(line.number, line.text, f"{end} takes no values")
                return line.number
            if kw in outer:
                self.log.error(line.number, line.text, f"{what} is not closed by {end} before this line")
                return 0
            self._advance()
            if kw in handlers:
                self._run(line, handlers[kw])
            elif point is not None and kw[:1].isdigit():  # meant as a point: say why it is not one
                self._run(line, point)
            else:
                self.log.error(line.number, line.text, f"unexpected line in {what}")
        self.log.error(self.last_line, "", f"{what} is not closed by {end} at the end of the file")
        return 0

    def _guard(self, line: Line, end: str, outer: set[str], body: Callable[[], None]) -> None:
        """Run a block parser; if its opening line is unreadable, skip the block."""
        try:
            body()
        except _BadHead as exc:
            self._skip(line, str(exc), end, outer)

    def _skip(self, line: Line, reason: str, end: str, outer: set[str]) -> None:
        """Report a block whose id is unreadable once, and skip its body quietly."""
        self.log.error(line.number, line.text, reason)
        while (nxt := self._peek()) is not None and nxt.keyword not in outer:
            self._advance()
            if nxt.keyword == end:
                return

    def _once(self, seen: dict[str, int], line: Line) -> None:
        """Header lines may appear once per block; a repeat is an error."""
        if line.keyword in seen:
            raise _Bad(f"{line.keyword} repeated (first on line {seen[line.keyword]})")
        seen[line.keyword] = line.number

    # -- file -----------------------------------------------------------------------------
    def parse(self) -> Rndf:
        rndf = Rndf(path=self.log.path, name="", num_segments=-1, num_zones=-1)
        seen: dict[str, int] = {}

        def header(store: Callable[[str], None]) -> Handler:
            def fn(line: Line) -> None:
                self._once(seen, line)
                store(_args(line, 1)[0])

            return fn

        heads = {
            "RNDF_name": header(lambda v: setattr(rndf, "name", v)),
            "num_segments": header(lambda v: setattr(rndf, "num_segments", _int(v, "num_segments"))),
            "num_zones": header(lambda v: setattr(rndf, "num_zones", _int(v, "num_zones"))),
            "format_version": header(lambda v: setattr(rndf, "format_version", v)),
            "creation_date": header(lambda v: setattr(rndf, "creation_date", v)),
        }
        handlers: dict[str, Handler] = {
            **heads,
            "segment": lambda line: self._guard(line, "end_segment", _TOP,
                                                lambda: rndf.segments.append(self._segment(line))),
            "zone": lambda line: self._guard(line, "end_zone", _TOP,
                                             lambda: rndf.zones.append(self._zone(line))),
        }
        end_line = self._block("the file", "end_file", handlers, outer=set())
        for key in ("RNDF_name", "num_segments", "num_zones"):
            if key not in seen:
                self.log.error(1, "", f"the file has no {key} line")
        if end_line and (extra := self._peek()) is not None:
            self.log.error(extra.number, extra.text, "text after end_file")
        for _ in self.lines:  # read to the end: comment errors there, and progress reaches 100 %
            pass
        rndf.header_lines = seen
        validate(rndf, self.log)
        rndf.warnings = self.log.warnings
        return rndf

    # -- segments and lanes ---------------------------------------------------------------
    def _segment(self, line: Line) -> Segment:
        seg_id = _head(lambda: _int(_args(line, 1)[0], "segment id"))
        seg = Segment(id=seg_id, num_lanes=-1, line=line.number)
        seen: dict[str, int] = {}

        def num_lanes(ln: Line) -> None:
            self._once(seen, ln)
            seg.num_lanes = _int(_args(ln, 1)[0], "num_lanes")
            seg.num_lanes_line = ln.number

        def name(ln: Line) -> None:
            self._once(seen, ln)
            seg.name = _args(ln, 1)[0]

        def lane(ln: Line) -> None:
            self._guard(ln, "end_lane", {"lane", "end_segment"} | _TOP,
                        lambda: seg.lanes.append(self._lane(ln, seg.id)))

        self._block(f"segment {seg.id}", "end_segment",
                    {"num_lanes": num_lanes, "segment_name": name, "lane": lane}, outer=_TOP)
        if "num_lanes" not in seen:
            self.log.error(line.number, line.text, f"segment {seg.id} has no num_lanes line")
        return seg

    def _lane(self, line: Line, segment: int) -> Lane:
        lid = _head(lambda: _lane_id(_args(line, 1)[0]))
        if lid.a != segment:
            self.log.error(line.number, line.text, f"lane {lid} is inside segment {segment}")
        lane = Lane(id=lid, num_waypoints=-1, line=line.number)
        seen: dict[str, int] = {}
        first_point = [0]

        def header(attr: str, conv: Callable[[str], object]) -> Handler:
            def fn(ln: Line) -> None:
                self._once(seen, ln)
                if first_point[0]:
                    self.log.warn(ln.number, ln.text, f"{ln.keyword} after the waypoints (DARPA puts it before)")
                setattr(lane, attr, conv(_args(ln, 1)[0]))

            return fn

        def checkpoint(ln: Line) -> None:
            wid_s, num_s = _args(ln, 2)
            lane.checkpoints.append(Checkpoint(_wid(wid_s), _int(num_s, "checkpoint number"), ln.number))

        def stop(ln: Line) -> None:
            lane.stops.append(_wid(_args(ln, 1)[0]))
            lane.stop_lines.append(ln.number)

        def exit_(ln: Line) -> None:
            a, b = _args(ln, 2)
            lane.exits.append(Exit(_wid(a), _wid(b), ln.number))

        def point(ln: Line) -> None:
            first_point[0] = first_point[0] or ln.number
            lane.waypoints.append(_counted(lane, ln))

        self._block(f"lane {lid}", "end_lane", {
            "num_waypoints": header("num_waypoints", lambda v: _int(v, "num_waypoints")),
            "lane_width": header("width_ft", lambda v: _width(v, "lane_width")),
            "left_boundary": header("left_boundary", str),
            "right_boundary": header("right_boundary", str),
            "checkpoint": checkpoint, "stop": stop, "exit": exit_,
        }, outer={"lane", "end_segment"} | _TOP, point=point)
        if "num_waypoints" not in seen:
            self.log.error(line.number, line.text, f"lane {lid} has no num_waypoints line")
        lane.num_waypoints_line = seen.get("num_waypoints", line.number)
        return lane

    # -- zones ----------------------------------------------------------------------------
    def _zone(self, line: Line) -> Zone:
        zone_id = _head(lambda: _int(_args(line, 1)[0], "zone id"))
        zone = Zone(id=zone_id, num_spots=-1, line=line.number)
        seen: dict[str, int] = {}

        def num_spots(ln: Line) -> None:
            self._once(seen, ln)
            zone.num_spots = _int(_args(ln, 1)[0], "num_spots")
            zone.num_spots_line = ln.number

        def name(ln: Line) -> None:
            self._once(seen, ln)
            zone.name = _args(ln, 1)[0]

        def perimeter(ln: Line) -> None:
            self._once(seen, ln)
            self._guard(ln, "end_perimeter", {"spot", "end_zone"} | _TOP,
                        lambda: setattr(zone, "perimeter", self._perimeter(ln, zone.id)))

        def spot(ln: Line) -> None:
            self._guard(ln, "end_spot", {"spot", "end_zone", "perimeter"} | _TOP,
                        lambda: zone.spots.append(self._spot(ln, zone.id)))

        self._block(f"zone {zone.id}", "end_zone", {
            "num_spots": num_spots, "zone_name": name, "perimeter": perimeter, "spot": spot,
        }, outer=_TOP)
        if "num_spots" not in seen:
            self.log.error(line.number, line.text, f"zone {zone.id} has no num_spots line")
        if zone.perimeter is None:
            self.log.error(line.number, line.text, f"zone {zone.id} has no perimeter")
        return zone

    def _perimeter(self, line: Line, zone: int) -> Perimeter:
        pid = _head(lambda: _lane_id(_args(line, 1)[0]))
        if pid != LaneId(zone, 0):
            self.log.error(line.number, line.text, f"the perimeter of zone {zone} must be {zone}.0, not {pid}")
        per = Perimeter(id=pid, num_points=-1, line=line.number)
        seen: dict[str, int] = {}

        def num_points(ln: Line) -> None:
            self._once(seen, ln)
            per.num_points = _int(_args(ln, 1)[0], "num_perimeterpoints")
            per.num_points_line = ln.number
            if per.exits or per.points:
                # swri_site_visit_with_zones.rndf zone 4 does this; teams' parsers accepted it.
                self.log.warn(ln.number, ln.text, "num_perimeterpoints after exit or point lines (DARPA puts it first)")

        def exit_(ln: Line) -> None:
            a, b = _args(ln, 2)
            per.exits.append(Exit(_wid(a), _wid(b), ln.number))

        def point(ln: Line) -> None:
            per.points.append(_counted(per, ln))

        self._block(f"perimeter {pid}", "end_perimeter",
                    {"num_perimeterpoints": num_points, "exit": exit_},
                    outer={"spot", "end_zone"} | _TOP, point=point)
        if "num_perimeterpoints" not in seen:
            self.log.error(line.number, line.text, f"perimeter {pid} has no num_perimeterpoints line")
        return per

    def _spot(self, line: Line, zone: int) -> Spot:
        sid = _head(lambda: _lane_id(_args(line, 1)[0]))
        if sid.a != zone or sid.b == 0:
            self.log.error(line.number, line.text, f"spot {sid} is not a spot id {zone}.N (N >= 1) of zone {zone}")
        spot = Spot(id=sid, line=line.number)
        seen: dict[str, int] = {}

        def width(ln: Line) -> None:
            self._once(seen, ln)
            spot.width_ft = _width(_args(ln, 1)[0], "spot_width")

        def checkpoint(ln: Line) -> None:
            wid_s, num_s = _args(ln, 2)
            spot.checkpoints.append(Checkpoint(_wid(wid_s), _int(num_s, "checkpoint number"), ln.number))

        def point(ln: Line) -> None:
            spot.points.append(_counted(spot, ln))

        self._block(f"spot {sid}", "end_spot", {"spot_width": width, "checkpoint": checkpoint},
                    outer={"spot", "end_zone", "perimeter"} | _TOP, point=point)
        return spot


def parse_rndf(text: str, path: str | Path = "<string>", progress: Progress | None = None) -> Rndf:
    """Parse RNDF text; raises RndfError listing every error found.

    `progress(fraction)`, if given, is called every few thousand lines with the fraction of
    the text read (the caller decides whether and when to show it).
    """
    parser = _Parser(text, str(path), progress)
    rndf = parser.parse()
    if parser.log.errors:
        raise RndfError(sorted(parser.log.errors, key=lambda e: e.line))
    return rndf


def load_rndf(path: str | Path, progress: Progress | None = None) -> Rndf:
    """Read and parse an RNDF file (any of LF/CRLF, latin-1 tolerant); `progress` as `parse_rndf`."""
    p = Path(path)
    return parse_rndf(p.read_bytes().decode("utf-8", errors="replace"), p, progress)
