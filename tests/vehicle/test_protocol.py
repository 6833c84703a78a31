"""The wire format: round trips, and every kind of bad datagram refused with its kind."""

from __future__ import annotations

import struct

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hal.vehicle import protocol as p
from tests.vehicle.paths import crumbs, curve_xy


def test_breadcrumbs_round_trip_is_exact() -> None:
    msg = crumbs(curve_xy(), 5.0, path_id=42)
    frame, back = p.decode(p.encode_breadcrumbs(msg, sequence=7))
    assert frame.type is p.MsgType.BREADCRUMBS and frame.sequence == 7
    assert isinstance(back, p.WireBreadcrumbs)
    assert np.array_equal(back.latitude, msg.latitude) and np.array_equal(back.longitude, msg.longitude)
    assert np.array_equal(back.speed_limit, msg.speed_limit)
    assert (back.lane_width, back.segment_id, back.lane_id, back.path_id) == (3.6, 1, 1, 42)


def test_state_round_trip_and_layout() -> None:
    st_ = p.WireState(stamp=10**18, latitude=29.4, longitude=-98.6, heading=271.5, speed=4.5, yaw_rate=-3.0,
                      acceleration=0.2, steering=-1.5, gps_ok=False)
    data = p.encode_state(st_, sequence=0xFFFFFFFF)
    assert data[:4] == b"DXVL" and data[4] == 1 and data[5] == 2
    assert struct.unpack("!I", data[8:12])[0] == 0xFFFFFFFF
    assert isinstance(msgpack.unpackb(data[12:]), dict)
    _, back = p.decode(data)
    assert back == st_


def _frame(body: object, version: int = 1, kind: int = 1, magic: bytes = b"DXVL") -> bytes:
    return struct.pack("!4sBBHI", magic, version, kind, 0, 1) + msgpack.packb(body, use_bin_type=True)


GOOD = msgpack.unpackb(p.encode_breadcrumbs(crumbs(curve_xy(), 5.0), 1)[12:])


@pytest.mark.parametrize(("data", "kind"), [
    (b"\x00" * (p.MAX_DATAGRAM + 1), "oversized"),
    (b"DXVL\x01", "malformed"),
    (_frame(GOOD, magic=b"XXXX"), "malformed"),
    (_frame(GOOD, version=2), "version"),
    (_frame(GOOD, kind=99), "type"),
    (b"DXVL\x01\x01\x00\x00\x00\x00\x00\x01\xc1", "malformed"),  # 0xc1 is never valid msgpack
    (_frame([1, 2, 3]), "malformed"),
    (_frame({**GOOD, "lat": GOOD["lat"][:-8]}), "malformed"),  # lengths differ
    (_frame({**GOOD, "lat": b"123"}), "malformed"),  # not whole float64s
    (_frame({**GOOD, "speed": np.full(len(GOOD["speed"]) // 8, -1.0).tobytes()}), "malformed"),
    (_frame({**GOOD, "lat": np.full(len(GOOD["lat"]) // 8, np.nan).tobytes()}), "malformed"),
    (_frame({**GOOD, "lane_width": "wide"}), "malformed"),
    (_frame({k: v for k, v in GOOD.items() if k != "stamp"}), "malformed"),
    (_frame({**GOOD, "lat": b"", "lon": b"", "speed": b""}), "malformed"),  # no points
    (_frame({"stamp": 1, "lat": 95.0, "lon": 0.0, "heading": 0.0}, kind=2), "malformed"),
    (_frame({"stamp": 1, "lat": 1.0, "lon": 0.0, "heading": True}, kind=2), "malformed"),
])
def test_bad_datagrams_are_refused_by_kind(data: bytes, kind: str) -> None:
    with pytest.raises(p.ProtocolError) as info:
        p.decode(data)
    assert info.value.kind == kind


def test_encoder_refuses_what_the_decoder_would() -> None:
    big = crumbs(np.zeros((p.MAX_POINTS + 1, 2)), 1.0)
    with pytest.raises(ValueError, match="1..1000 points"):
        p.encode_breadcrumbs(big, 1)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=200))
def test_random_bytes_only_ever_raise_protocol_error(data: bytes) -> None:
    for prefix in (b"", b"DXVL\x01\x01\x00\x00\x00\x00\x00\x01", b"DXVL\x01\x02\x00\x00\x00\x00\x00\x01"):
        try:
            p.decode(prefix + data)
        except p.ProtocolError:
            pass
