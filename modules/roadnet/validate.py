"""Structural checks of a parsed RNDF: header counts, duplicate ids and dangling references.

What is an error and what only a warning (docs/rndf.md has the table):
- errors: a count that disagrees with its header, a duplicate id, a reference (checkpoint, stop,
  exit) to a point that does not exist, a waypoint id that is not the next one of its lane, a
  spot without exactly two points;
- warnings, because real files do it and DARPA's teams accepted it: a checkpoint, stop or exit
  listed under a lane other than its waypoint's, a repeated identical exit, and header lines out
  of DARPA's order (reported by the parser).
"""

from __future__ import annotations

from collections.abc import Iterable

from modules.roadnet.errors import IssueLog
from modules.roadnet.model import Exit, LaneId, Rndf, Waypoint, Wid


def _count(log: IssueLog, line: int, what: str, declared: int, found: int) -> None:
    if declared >= 0 and declared != found:
        log.error(line, f"{what} {declared}", f"{what} says {declared} but {found} found")


def _sequence(log: IssueLog, owner: LaneId, kind: str, points: list[Waypoint], unreadable: int) -> None:
    """Point k of lane a.b must be a.b.k: the ids are the order of travel."""
    if unreadable:  # positions are unknown once a line was lost; that line is the error
        return
    for k, p in enumerate(points, start=1):
        if p.id.lane != owner:
            log.error(p.line, str(p.id), f"waypoint {p.id} is listed in {kind} {owner}")
        elif p.id.c != k:
            log.error(p.line, str(p.id), f"waypoint {p.id} is out of order: expected {owner}.{k}")


def _refs(log: IssueLog, known: dict[Wid, Waypoint], owner: LaneId, kind: str,
          items: Iterable[tuple[str, int, Wid, bool]]) -> None:
    """(keyword, line, waypoint, must-be-own) -> errors for dangling, warnings for foreign."""
    for keyword, line, wid, own in items:
        if wid not in known:
            log.error(line, f"{keyword} {wid}", f"{keyword} refers to waypoint {wid}, which does not exist")
        elif own and wid.lane != owner:
            log.warn(line, f"{keyword} {wid}", f"{keyword} of waypoint {wid} is listed under {kind} {owner}")


def _exits(log: IssueLog, known: dict[Wid, Waypoint], owner: LaneId, kind: str, exits: list[Exit]) -> None:
    seen: dict[tuple[Wid, Wid], int] = {}
    for e in exits:
        text = f"exit {e.start} {e.end}"
        _refs(log, known, owner, kind, [("exit", e.line, e.start, True)])
        if e.end not in known:
            log.error(e.line, text, f"exit leads to waypoint {e.end}, which does not exist")
        if (e.start, e.end) in seen:
            log.warn(e.line, text, f"the same exit is already on line {seen[(e.start, e.end)]}")
        seen.setdefault((e.start, e.end), e.line)


def _points(log: IssueLog, rndf: Rndf) -> dict[Wid, Waypoint]:
    """All points by id; a repeated id is an error at its second line."""
    known: dict[Wid, Waypoint] = {}
    groups: list[list[Waypoint]] = [lane.waypoints for lane in rndf.lanes]
    for z in rndf.zones:
        groups += [z.perimeter.points] if z.perimeter else []
        groups += [s.points for s in z.spots]
    for group in groups:
        for p in group:
            if p.id in known:
                log.error(p.line, str(p.id), f"duplicate waypoint id {p.id} (first on line {known[p.id].line})")
            else:
                known[p.id] = p
    return known


def _ids(log: IssueLog, rndf: Rndf) -> None:
    blocks: dict[int, int] = {}
    for kind, block_id, line in [("segment", s.id, s.line) for s in rndf.segments] + [
        ("zone", z.id, z.line) for z in rndf.zones
    ]:
        if block_id in blocks:
            log.error(line, f"{kind} {block_id}", f"duplicate segment/zone id {block_id} (first on line {blocks[block_id]})")
        blocks.setdefault(block_id, line)
    for seg in rndf.segments:
        lanes: dict[LaneId, int] = {}
        for lane in seg.lanes:
            if lane.id in lanes:
                log.error(lane.line, f"lane {lane.id}", f"duplicate lane id {lane.id} (first on line {lanes[lane.id]})")
            lanes.setdefault(lane.id, lane.line)
    for z in rndf.zones:
        spots: dict[LaneId, int] = {}
        for s in z.spots:
            if s.id in spots:
                log.error(s.line, f"spot {s.id}", f"duplicate spot id {s.id} (first on line {spots[s.id]})")
            spots.setdefault(s.id, s.line)
    numbers: dict[int, int] = {}
    for cp in rndf.checkpoints:
        if cp.number in numbers:
            log.error(cp.line, f"checkpoint {cp.waypoint} {cp.number}",
                      f"duplicate checkpoint number {cp.number} (first on line {numbers[cp.number]})")
        numbers.setdefault(cp.number, cp.line)


def validate(rndf: Rndf, log: IssueLog) -> None:
    """Append every count, id and reference problem of `rndf` to `log`."""
    heads = rndf.header_lines
    _count(log, heads.get("num_segments", 0), "num_segments", rndf.num_segments, len(rndf.segments))
    _count(log, heads.get("num_zones", 0), "num_zones", rndf.num_zones, len(rndf.zones))
    _ids(log, rndf)
    known = _points(log, rndf)
    for seg in rndf.segments:
        _count(log, seg.num_lanes_line or seg.line, "num_lanes", seg.num_lanes, len(seg.lanes))
        for lane in seg.lanes:
            _count(log, lane.num_waypoints_line or lane.line, "num_waypoints", lane.num_waypoints,
                   len(lane.waypoints) + lane.unreadable)
            _sequence(log, lane.id, "lane", lane.waypoints, lane.unreadable)
            _refs(log, known, lane.id, "lane",
                  [("checkpoint", c.line, c.waypoint, True) for c in lane.checkpoints]
                  + [("stop", ln, w, True) for w, ln in zip(lane.stops, lane.stop_lines, strict=False)])
            _exits(log, known, lane.id, "lane", lane.exits)
    for z in rndf.zones:
        _count(log, z.num_spots_line or z.line, "num_spots", z.num_spots, len(z.spots))
        if z.perimeter is not None:
            per = z.perimeter
            _count(log, per.num_points_line or per.line, "num_perimeterpoints", per.num_points,
                   len(per.points) + per.unreadable)
            _sequence(log, per.id, "perimeter", per.points, per.unreadable)
            _exits(log, known, per.id, "perimeter", per.exits)
        for s in z.spots:
            _sequence(log, s.id, "spot", s.points, s.unreadable)
            if len(s.points) + s.unreadable != 2:
                log.error(s.line, f"spot {s.id}", f"spot {s.id} has {len(s.points)} waypoints; a spot has exactly 2")
            _refs(log, known, s.id, "spot", [("checkpoint", c.line, c.waypoint, True) for c in s.checkpoints])
