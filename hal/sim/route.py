"""The route through an RNDF: a list of lanes, or an MDF's checkpoints joined by the shortest
chain of lane exits (thesis 5.1, 9.1). Pieces are (lane, s from, s to) on the RNDF centrelines.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

from modules.roadnet import LaneId, RoadGraph, Wid, load_mdf


@dataclass(frozen=True)
class Piece:
    lane: LaneId
    s0: float
    s1: float


def parse_lane(text: str) -> LaneId:
    parts = str(text).split(".")
    if len(parts) != 2 or not all(p.isdigit() for p in parts):
        raise ValueError(f"lane id {text!r} is not SEGMENT.LANE, e.g. 1.1")
    return LaneId(int(parts[0]), int(parts[1]))


def pieces_from_lanes(graph: RoadGraph, lanes: list[str]) -> list[Piece]:
    """Each lane driven from its entry (where the previous lane's exit lands) to its next exit
    onto the following lane (or its end)."""
    ids = [parse_lane(t) for t in lanes]
    for lid in ids:
        if lid not in graph.lanes:
            raise ValueError(f"lane {lid} is not in {graph.rndf.path}; lanes: {', '.join(map(str, graph.lanes))}")
    out: list[Piece] = []
    s_in = 0.0
    for k, lid in enumerate(ids):
        geo = graph.lanes[lid]
        s_out = geo.length
        if k + 1 < len(ids):
            nxt = [x for x in graph.successors(lid, s_in) if x.lane == ids[k + 1]]
            if not nxt:  # the car cannot drive from one to the other: no jump across the map
                raise ValueError(f"lane {lid} has no exit onto lane {ids[k + 1]} (beyond {s_in:.1f} m "
                                 f"along {lid}); consecutive route lanes must be joined by an exit")
            s_out = nxt[0].s_from
            out.append(Piece(lid, s_in, s_out))
            s_in = nxt[0].s_to
            continue
        out.append(Piece(lid, s_in, s_out))
    return out


def pieces_from_mdf(graph: RoadGraph, mdf_path: str) -> list[Piece]:
    """The MDF's checkpoints in order, joined by the shortest lane chains (Dijkstra on exits)."""
    mdf = load_mdf(mdf_path)
    where: dict[int, Wid] = {c.number: c.waypoint for lane in graph.rndf.lanes for c in lane.checkpoints}
    missing = [n for n in mdf.checkpoints if n not in where]
    zoned = {c.number: c.waypoint for z in graph.rndf.zones for spot in z.spots for c in spot.checkpoints}
    if missing and missing[0] in zoned:
        n = missing[0]
        raise ValueError(f"{mdf_path}: checkpoint {n} is in zone {zoned[n].a} (spot {zoned[n].lane}); "
                         "zone checkpoints are not supported in simulated routes (only lane checkpoints)")
    if missing:
        raise ValueError(f"{mdf_path}: checkpoint {missing[0]} is not in {graph.rndf.path}")
    stops = [(where[n].lane, graph.lanes[where[n].lane].s_of(where[n])) for n in mdf.checkpoints]
    out: list[Piece] = []
    lane, s = stops[0]
    for target_lane, target_s in stops[1:]:
        chain = _shortest(graph, lane, s, target_lane, target_s)
        if chain is None:
            raise ValueError(f"{mdf_path}: no route from lane {lane} to lane {target_lane}")
        out.extend(chain)
        lane, s = target_lane, target_s
    return _merge(out)


def _shortest(graph: RoadGraph, lane: LaneId, s: float, goal: LaneId, goal_s: float) -> list[Piece] | None:
    if lane == goal and goal_s >= s:
        return [Piece(lane, s, goal_s)]
    heap: list[tuple[float, int, LaneId, float, list[Piece]]] = [(0.0, 0, lane, s, [])]
    seen: set[tuple[LaneId, float]] = set()
    counter = 1
    while heap:
        cost, _, cur, s_in, path = heapq.heappop(heap)
        if (cur, round(s_in, 1)) in seen:
            continue
        seen.add((cur, round(s_in, 1)))
        if cur == goal and goal_s >= s_in and path:
            return [*path, Piece(cur, s_in, goal_s)]
        for x in graph.successors(cur, s_in):
            if x.lane not in graph.lanes:
                continue
            step = Piece(cur, s_in, x.s_from)
            heapq.heappush(heap, (cost + x.s_from - s_in, counter, x.lane, x.s_to, [*path, step]))
            counter += 1
    return None


def _merge(pieces: list[Piece]) -> list[Piece]:
    out: list[Piece] = []
    for p in pieces:
        if p.s1 - p.s0 < 1e-6:
            continue
        if out and out[-1].lane == p.lane and abs(out[-1].s1 - p.s0) < 1e-6:
            out[-1] = Piece(p.lane, out[-1].s0, p.s1)
        else:
            out.append(p)
    return out
