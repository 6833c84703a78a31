"""A Global Mapper answering UDP map queries from a parsed RNDF (thesis 5.1, 9.1: "These GPS
point sequences are stored in the Global Mapper ... Communication with the Global Mapper is
accomplished via UDP queries").

`MapService` is the pure part (a query in, a response out, from a `RoadGraph`); `MapperServer`
puts it on a UDP socket, answering the sender of each query from the accepted peers.
Run: python -m hal.vehicle.mapper --rndf FILE [--mdf FILE] --listen HOST:PORT --peer HOST:PORT
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import sys
from collections.abc import Callable, Iterable
from dataclasses import replace

import numpy as np

from hal.vehicle.checks import addr_arg
from hal.vehicle.link import Addr, Link, Received, parse_addr
from hal.vehicle.mapper_protocol import (
    MapExit,
    MapQuery,
    MapResponse,
    MapStatus,
    encode_response,
    query_from_body,
)
from hal.vehicle.protocol import MAX_POINTS, MsgType, ProtocolError
from hal.vehicle.signals import stop_event
from modules.roadnet import LaneId, Mdf, RoadGraph


class MapService:
    """Answers map queries from a road graph and, if given, an MDF's speed limits."""

    def __init__(self, graph: RoadGraph, mdf: Mdf | None = None) -> None:
        self.graph = graph
        self.speed = {s.id: s.max_mps for s in (mdf.speed_limits if mdf else [])}

    def answer(self, q: MapQuery, max_points: int = MAX_POINTS) -> MapResponse:
        """The lane centreline over the queried range, at most `max_points` points of it."""
        lane = self.graph.lanes.get(LaneId(q.segment_id, q.lane_id))
        if lane is None:
            return MapResponse(q.query_id, MapStatus.UNKNOWN_LANE, q.segment_id, q.lane_id)
        lo, hi = max(q.s_from, 0.0), min(q.s_to, lane.length)
        if hi < lo:
            return MapResponse(q.query_id, MapStatus.BAD_RANGE, q.segment_id, q.lane_id, lane_length=lane.length)
        # The points np.arange(lo, hi, spacing) would give, but never more than are returned:
        # 1e7 m at 0.05 m would be 1.6 GB.
        n = int(math.ceil((hi - lo) / q.spacing))
        s = lo + q.spacing * np.arange(min(n, max_points + 1))
        s = np.r_[s, hi] if len(s) == 0 or hi - s[-1] > 1e-9 else s
        truncated = len(s) > max_points
        s = s[:max_points]
        en = lane.curve.at(s)
        lat, lon = self.graph.frame.to_latlon(en[:, 0], en[:, 1])
        exits = tuple(MapExit(x.s_from, str(x.exit.start), str(x.exit.end))
                      for x in self.graph.successors(lane.id) if s[0] - 1e-6 <= x.s_from <= s[-1] + 1e-6)
        return MapResponse(
            q.query_id, MapStatus.OK, q.segment_id, q.lane_id, float(s[0]), float(s[-1]), lane.length,
            lat, lon, lane.width_m, self.speed.get(q.segment_id, 0.0), exits, truncated)


def _most(hi: int, make: Callable[[int], MapResponse], sequence: int) -> int:
    """The largest n in 1..hi whose response `make(n)` encodes within MAX_DATAGRAM; 0 if none.
    Bisection: the encoded size grows with n."""
    lo, best = 1, 0
    while lo <= hi:
        mid = (lo + hi) // 2
        try:
            encode_response(make(mid), sequence)
            best, lo = mid, mid + 1
        except ValueError:
            hi = mid - 1
    return best


class MapperServer:
    """MapService on a UDP socket: a response to the sender of every valid query."""

    def __init__(self, service: MapService, listen: Addr, peers: Iterable[Addr]) -> None:
        self.service = service
        self.link = Link(listen, None, peers, [MsgType.MAP_QUERY], self._on_query)
        self.answered = 0
        self.cut = 0  # responses cut to fit one datagram

    def respond(self, q: MapQuery, sequence: int) -> bytes:
        """The answer to `q` as one datagram. One too big for a datagram (a lane with hundreds
        of exits) is cut to the most points that fit and marked truncated, so the client
        queries on from its `s_to`; if even one point is too many, its exits are cut too."""
        r = self.service.answer(q)
        try:
            return encode_response(r, sequence)
        except ValueError:
            self.cut += 1
        m = _most(len(r.latitude) - 1, lambda m: self.service.answer(q, m), sequence)
        if m:
            return encode_response(self.service.answer(q, m), sequence)
        one = replace(self.service.answer(q, 1), truncated=True)
        k = _most(len(one.exits) - 1, lambda k: replace(one, exits=one.exits[:k]), sequence)
        return encode_response(replace(one, exits=one.exits[:k]), sequence)

    async def open(self) -> Addr:
        return await self.link.open()

    def _on_query(self, got: Received) -> None:
        try:
            query = query_from_body(got.message)
        except ProtocolError as exc:
            self.link.stats.dropped[exc.kind] += 1
            self.link.stats.received -= 1  # it passed the header checks but is no query
            return
        # send_encoded: the sequence number is taken only once the datagram exists.
        self.link.send_encoded(lambda seq: self.respond(query, seq), got.source)
        self.answered += 1

    def close(self) -> None:
        self.link.close()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hal.vehicle.mapper", description=(
        "Global Mapper: answers UDP map queries (lane id + range of distance along) with lane "
        "centreline points interpolated from an RNDF. Prints {\"listening\": [host, port]} when ready."))
    ap.add_argument("--rndf", required=True, help="the RNDF to serve")
    ap.add_argument("--mdf", help="an MDF whose speed limits are returned with the lanes")
    ap.add_argument("--listen", default="127.0.0.1:0", type=addr_arg(),
                    help="host:port to answer on (default 127.0.0.1:0; port 0 = a free port)")
    ap.add_argument("--peer", action="append", required=True, type=addr_arg(),
                    help="host:port allowed to query (port 0 = any)")
    args = ap.parse_args(argv)
    from modules.roadnet import RouteFileError, load_mdf, load_rndf

    try:
        rndf = load_rndf(args.rndf)
        mdf = load_mdf(args.mdf) if args.mdf else None
        server = MapperServer(MapService(RoadGraph(rndf), mdf), parse_addr(args.listen),
                              [parse_addr(p) for p in args.peer])
    except RouteFileError as exc:
        print(exc.report(), file=sys.stderr)
        return 2
    except (OSError, ValueError) as exc:
        print(f"mapper: {exc}", file=sys.stderr)
        return 2
    return asyncio.run(_serve(server, args.listen))


async def _serve(server: MapperServer, listen: str) -> int:
    stop = stop_event()
    try:
        host, port = await server.open()
    except OSError as exc:
        print(f"mapper: cannot bind {listen}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    print(json.dumps({"listening": [host, port]}), flush=True)
    await stop.wait()
    server.close()
    print(json.dumps({"answered": server.answered, "cut": server.cut, "stats": server.link.stats.as_dict()}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
