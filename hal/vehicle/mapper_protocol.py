"""The Global Mapper's UDP query/response protocol (thesis 5.1: "the Global Mapper uses a
custom UDP query system to receive data requests and then sends out a UDP response with the
requested data"; 9.1: the Lane Observer's query sequence).

Same framing as the vehicle link (`protocol`: magic, version, type, sequence, msgpack body).
A query names a lane and a range of distance along it; the response holds the lane centreline
over that range as lat/lon points `spacing` apart, the lane width, the speed limit and the
exits in that range, so the Lane Observer can chain queries through intersections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hal.vehicle.protocol import (
    MAX_POINTS,
    MsgType,
    ProtocolError,
    array_field,
    encode_frame,
    get_field,
    int_field,
    num_field,
    pack_array,
)


class MapStatus(IntEnum):
    OK = 0
    UNKNOWN_LANE = 1
    BAD_RANGE = 2


@dataclass(frozen=True)
class MapQuery:
    query_id: int
    segment_id: int
    lane_id: int
    s_from: float  # m along the lane from its first waypoint
    s_to: float  # m; beyond the lane's end is clipped
    spacing: float = 1.0  # m between returned points


@dataclass(frozen=True)
class MapExit:
    s: float  # m along the queried lane
    start: str  # waypoint id "s.l.w"
    end: str  # waypoint or perimeter point id


@dataclass(frozen=True)
class MapResponse:
    query_id: int
    status: MapStatus
    segment_id: int
    lane_id: int
    s_from: float = 0.0  # the range actually returned
    s_to: float = 0.0
    lane_length: float = 0.0
    latitude: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    longitude: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    lane_width: float = 0.0  # m
    speed_limit: float = 0.0  # m/s, 0 = none known
    exits: tuple[MapExit, ...] = ()
    truncated: bool = False  # the range held more points than MAX_POINTS or than fit in a datagram


def encode_query(q: MapQuery, sequence: int) -> bytes:
    return encode_frame(MsgType.MAP_QUERY, sequence, {
        "query": q.query_id, "segment": q.segment_id, "lane": q.lane_id,
        "s_from": float(q.s_from), "s_to": float(q.s_to), "spacing": float(q.spacing)})


def query_from_body(body: dict[str, Any]) -> MapQuery:
    return MapQuery(query_id=int_field(body, "query"), segment_id=int_field(body, "segment"), lane_id=int_field(body, "lane"),
                    s_from=num_field(body, "s_from", -1e7, 1e7), s_to=num_field(body, "s_to", -1e7, 1e7),
                    spacing=num_field(body, "spacing", 0.05, 1000.0, 1.0))


def encode_response(r: MapResponse, sequence: int) -> bytes:
    return encode_frame(MsgType.MAP_RESPONSE, sequence, {
        "query": r.query_id, "status": int(r.status), "segment": r.segment_id, "lane": r.lane_id,
        "s_from": float(r.s_from), "s_to": float(r.s_to), "length": float(r.lane_length),
        "lat": pack_array(r.latitude), "lon": pack_array(r.longitude), "lane_width": float(r.lane_width),
        "speed_limit": float(r.speed_limit), "truncated": bool(r.truncated),
        "exits": [[float(e.s), e.start, e.end] for e in r.exits]})


def response_from_body(body: dict[str, Any]) -> MapResponse:
    try:
        status = MapStatus(int_field(body, "status"))
    except ValueError:
        raise ProtocolError("malformed", f"unknown status {body.get('status')!r}") from None
    lat, lon = array_field(body, "lat"), array_field(body, "lon")
    if len(lat) != len(lon) or len(lat) > MAX_POINTS:
        raise ProtocolError("malformed", "lat/lon lengths differ or exceed the point limit")
    exits = []
    for item in get_field(body, "exits", list):
        if not (isinstance(item, list) and len(item) == 3 and isinstance(item[0], (int, float))
                and not isinstance(item[0], bool) and math.isfinite(item[0])
                and isinstance(item[1], str) and isinstance(item[2], str)):
            raise ProtocolError("malformed", f"bad exit entry {item!r}")
        exits.append(MapExit(float(item[0]), item[1], item[2]))
    return MapResponse(
        query_id=int_field(body, "query"), status=status, segment_id=int_field(body, "segment"), lane_id=int_field(body, "lane"),
        s_from=num_field(body, "s_from"), s_to=num_field(body, "s_to"), lane_length=num_field(body, "length", 0.0),
        latitude=lat, longitude=lon, lane_width=num_field(body, "lane_width", 0.0),
        speed_limit=num_field(body, "speed_limit", 0.0), exits=tuple(exits),
        truncated=bool(get_field(body, "truncated", bool, False)))
