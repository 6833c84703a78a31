"""The streaming parser: resync, truncation, handshakes, fault counts, and a fuzz."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hal.sick import replies as rep
from hal.sick.parser import Handshake, StreamParser
from hal.sick.ranges import RangeCoding
from hal.sick.telegram import ACK, NAK, Telegram, reply


def _scan_frame(index: int) -> bytes:
    data = rep.encode_range_reflectivity(np.full(181, 7.0), np.full(181, ACK), RangeCoding(),
                                         indices=(index, index))
    return reply(0xC4, data)


def _telegrams(events: list) -> list[Telegram]:
    return [e for e in events if isinstance(e, Telegram)]


def test_handshake_bytes_inside_data_are_not_handshakes() -> None:
    p = StreamParser()
    frame = _scan_frame(5)  # reflectivity bytes are all 06h
    events = p.feed(bytes([ACK]) + frame + bytes([NAK]))
    assert events[0] == Handshake(True) and events[-1] == Handshake(False)
    assert len(_telegrams(events)) == 1 and p.stats.acks == 1 and p.stats.naks == 1


def test_a_request_cuts_a_scan_short() -> None:
    """The host's 20h 25h interrupts a C4h; ACK and A0h follow at once (listing 4.3)."""
    p = StreamParser()
    a0 = reply(0xA0, b"\x00")
    events = p.feed(_scan_frame(1)[:300] + bytes([ACK]) + a0)
    assert _telegrams(events) == [Telegram(0x80, 0xA0, b"\x00", 0x10)]
    assert p.stats.truncated == 1 and p.pending == 0


def test_garbage_crc_and_silence_are_counted() -> None:
    p = StreamParser()
    bad = bytearray(_scan_frame(2))
    bad[100] ^= 0x40
    out = p.feed(b"\x11\x22\x33" + bytes(bad) + _scan_frame(3))
    assert [t.data[-2] for t in _telegrams(out)] == [3]
    assert p.stats.crc_errors == 1 and p.stats.garbage_bytes >= 3 and p.stats.resyncs >= 1
    p.feed(_scan_frame(4)[:50])
    assert p.pending == 50
    p.expire()
    assert p.pending == 0 and p.stats.truncated == 1


def test_byte_by_byte_feeding() -> None:
    p = StreamParser()
    frames = _scan_frame(7) + reply(0xB1, bytes(152)) + _scan_frame(8)
    got = [t for b in frames for t in _telegrams(p.feed(bytes([b])))]
    assert [t.command for t in got] == [0xC4, 0xB1, 0xC4]
    assert p.last_tail == [0]


def test_last_tail_locates_each_telegrams_end() -> None:
    p = StreamParser()
    a0 = reply(0xA0, b"\x00")
    p.feed(a0 + a0 + b"\x99\x98")
    assert p.last_tail == [len(a0) + 2, 2]


replies_st = st.builds(
    lambda cmd, data, status: Telegram(0x80, cmd, data, status),
    st.integers(0x80, 0xFF), st.binary(max_size=600), st.integers(0, 255))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.binary(max_size=80), replies_st), min_size=1, max_size=8),
       st.binary(max_size=40), st.randoms(use_true_random=False))
def test_fuzz_every_intact_telegram_is_recovered(pieces: list[tuple[bytes, Telegram]],
                                                 tail: bytes, rnd) -> None:
    stream = b"".join(garbage + tel.encode() for garbage, tel in pieces) + tail
    p = StreamParser()
    got: list[Telegram] = []
    i = 0
    while i < len(stream):
        n = rnd.randint(1, 700)
        got += _telegrams(p.feed(stream[i:i + n]))
        i += n
    p.expire()
    assert got == [tel for _garbage, tel in pieces]


requests_st = st.builds(lambda addr, cmd, data: Telegram(addr, cmd, data),
                        st.integers(0, 0x7F), st.integers(0, 0x7F), st.binary(max_size=60))


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.binary(max_size=30), requests_st), min_size=1, max_size=6))
def test_fuzz_the_device_side_recovers_every_request(
        pieces: list[tuple[bytes, Telegram]]) -> None:
    stream = b"".join(garbage + tel.encode() for garbage, tel in pieces)
    p = StreamParser(replies=False)
    got: list[Telegram] = []
    for i in range(0, len(stream), 7):
        got += _telegrams(p.feed(stream[i:i + 7]))
    p.expire()
    assert got == [tel for _garbage, tel in pieces]
