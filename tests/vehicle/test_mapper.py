"""The Global Mapper query/response protocol and server, on real loopback UDP sockets."""

from __future__ import annotations

import asyncio
import socket

import numpy as np
import pytest

from hal.vehicle.link import Link
from hal.vehicle.mapper import MapperServer, MapService
from hal.vehicle.mapper_protocol import MapQuery, MapStatus, encode_query, response_from_body
from hal.vehicle.protocol import MsgType, encode_frame
from modules.roadnet import RoadGraph, load_mdf, load_rndf
from tests.conftest import DATA

RNDF = DATA / "rndf"


@pytest.fixture(scope="module")
def service() -> MapService:
    graph = RoadGraph(load_rndf(RNDF / "swri_site_visit.rndf"))
    return MapService(graph, load_mdf(RNDF / "swri_site_visit.mdf"))


def test_answer_is_the_lane_centreline(service: MapService) -> None:
    r = service.answer(MapQuery(1, 1, 1, 20.0, 60.0, 1.0))
    assert r.status is MapStatus.OK and (r.s_from, r.s_to) == (20.0, 60.0) and len(r.latitude) == 41
    en = service.graph.frame.to_en(r.latitude, r.longitude)
    lane = service.graph.lanes[(1, 1)]
    assert np.abs(en - lane.curve.at(np.arange(20.0, 61.0))).max() < 1e-6
    assert r.lane_width == pytest.approx(15 * 0.3048) and r.speed_limit == pytest.approx(25 * 0.44704)
    end = service.answer(MapQuery(2, 1, 1, lane.length - 5, lane.length + 50))
    assert end.s_to == pytest.approx(lane.length)
    assert [(e.start, e.end) for e in end.exits] == [("1.1.19", "1.1.1"), ("1.1.19", "2.1.1"), ("1.1.19", "3.1.1")]
    assert service.answer(MapQuery(3, 9, 1, 0, 10)).status is MapStatus.UNKNOWN_LANE
    assert service.answer(MapQuery(4, 1, 1, 50, 10)).status is MapStatus.BAD_RANGE


def test_server_answers_queries_over_udp_and_drops_bad_ones(service: MapService) -> None:
    async def main() -> None:
        client = Link(("127.0.0.1", 0), None, [("127.0.0.1", 0)], [MsgType.MAP_RESPONSE])
        caddr = await client.open()
        server = MapperServer(service, ("127.0.0.1", 0), [caddr])
        saddr = await server.open()
        client.remote = saddr
        stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        stranger.bind(("127.0.0.1", 0))
        try:
            client.send_bytes(encode_query(MapQuery(7, 1, 2, 0.0, 30.0, 2.0), client.next_sequence()))
            got = await client.recv(3.0)
            assert got is not None
            r = response_from_body(got.message)
            assert r.query_id == 7 and r.status is MapStatus.OK and len(r.latitude) == 16
            first = service.graph.rndf.lane((1, 2)).waypoints[0]
            assert (r.latitude[0], r.longitude[0]) == pytest.approx((first.lat, first.lon), abs=1e-9)
            client.send_bytes(encode_frame(MsgType.MAP_QUERY, client.next_sequence(), {"query": 1}))
            stranger.sendto(encode_query(MapQuery(8, 1, 1, 0, 5), 1), saddr)
            client.send_bytes(encode_query(MapQuery(9, 1, 1, 0, 5), client.next_sequence()))
            got = await client.recv(3.0)
            assert got is not None and response_from_body(got.message).query_id == 9  # only 9 answered
            assert await client.recv(0.2) is None
            s = server.link.stats
            assert server.answered == 2 and s.dropped["malformed"] == 1 and s.dropped["peer"] == 1
        finally:
            server.close()
            client.close()
            stranger.close()

    asyncio.run(asyncio.wait_for(main(), 10))
