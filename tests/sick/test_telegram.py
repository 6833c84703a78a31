"""Frame codec, CRC and the reply/range codecs against the telegram listing's vectors."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hal.sick import commands as cmd
from hal.sick import replies as rep
from hal.sick.config import LmsConfig
from hal.sick.crc import crc16, crc16_reference
from hal.sick.emulator.scene import RoadScene, beam_azimuths, road_scan
from hal.sick.ranges import UNIT_CM, UNIT_MM, RangeCoding, decode_ranges, encode_ranges
from hal.sick.status import LmsStatus
from hal.sick.telegram import Telegram, TelegramError, decode, reply
from topics.messages import RangeFlag

# (hex, is_reply, address, command, data, status) - from the listing, CRCs checked by hand
VECTORS = [
    ("02 00 01 00 31 15 12", False, 0x00, 0x31, "", None),  # Table 7-31 status request
    ("02 00 01 00 3A 1E 12", False, 0x00, 0x3A, "", None),  # Table 7-55 type request
    ("02 00 02 00 20 48 58 08", False, 0x00, 0x20, "48", None),  # Table 7-18 500 kBd
    ("02 00 02 00 20 40 50 08", False, 0x00, 0x20, "40", None),  # 38400 Bd
    ("02 00 0A 00 20 00 53 49 43 4B 5F 4C 4D 53 BE C5", False, 0x00, 0x20,
     "00 53 49 43 4B 5F 4C 4D 53", None),  # Table 7-12 installation mode
    ("02 00 06 00 20 50 01 00 B5 00 68 B6", False, 0x00, 0x20, "50 01 00 B5 00", None),
    ("02 80 03 00 A0 00 10 16 0A", True, 0x80, 0xA0, "00", 0x10),  # Table 6-6
    ("02 80 07 00 BB 01 B4 00 32 00 10 03 9D", True, 0x80, 0xBB, "01 B4 00 32 00", 0x10),
]


@pytest.mark.parametrize(("hexstr", "is_reply", "address", "command", "data", "status"), VECTORS)
def test_listing_vectors_round_trip(hexstr: str, is_reply: bool, address: int, command: int,
                                    data: str, status: int | None) -> None:
    frame = bytes.fromhex(hexstr)
    tel = decode(frame, is_reply=is_reply)
    assert tel == Telegram(address, command, bytes.fromhex(data), status)
    assert tel.encode() == frame


TYPE_TEXT = "4C 4D 53 32 30 30 3B 33 30 31 30 36 33 3B 56 30 32 2E 31 30 20"
MORE_EXAMPLES = [  # further complete telegrams printed in the listing (table numbers)
    ("02 80 17 00 BA " + TYPE_TEXT + " 10 22 61", True),  # 7-57 type reply
    ("02 00 02 00 30 01 31 18", False),  # 6-16
    ("02 00 0A 00 20 30 53 49 43 4B 5F 4C 4D 53 EE F5", False),  # 7-16 test password
    ("02 00 06 00 20 27 1B 00 2B 01 FF FE", False),  # 7-14
    ("02 00 02 00 20 24 34 08", False),  # 6-13
    ("02 00 01 00 10 34 12", False),  # 7-3 reset
    ("02 00 05 00 3B B4 00 32 00 3B 1F", False),  # 7-59 (3Bh: not for the S14)
    ("02 00 23 00 77 00 00 46 00 00 00 01 00 00 02 02 02 00 00 0A 0A 50 64 00 0A 0A 50 80 00"
     " 0A 0A 50 64 00 00 00 00 02 00 7B 4B", False),  # 7-123 configuration
    ("02 80 02 00 91 10 79 30", True),  # 7-7
]


@pytest.mark.parametrize(("hexstr", "is_reply"), MORE_EXAMPLES)
def test_more_listing_examples_have_valid_crcs(hexstr: str, is_reply: bool) -> None:
    frame = bytes.fromhex(hexstr)
    assert decode(frame, is_reply=is_reply).encode() == frame


def test_the_two_misprinted_listing_examples_are_rejected() -> None:
    """Table 6-4 prints CRC 5F B2 for the installation-mode request (Table 7-12 has BE C5,
    which is what the CRC gives), and Table 6-2 prints 63 56 for the 90h power-on reply,
    one bit off the computed 63 5E. The parser must not accept either as printed."""
    with pytest.raises(TelegramError, match="CRC"):
        decode(bytes.fromhex("02 00 0A 00 20 00 53 49 43 4B 5F 4C 4D 53 5F B2"), is_reply=False)
    power_on = bytes.fromhex("02 80 17 00 90 " + TYPE_TEXT + " 10 63 56")
    with pytest.raises(TelegramError, match="5E63h"):
        decode(power_on, is_reply=True)


def test_builders_make_the_listing_telegrams() -> None:
    assert cmd.request_status() == bytes.fromhex("02 00 01 00 31 15 12")
    assert cmd.request_type() == bytes.fromhex("02 00 01 00 3A 1E 12")
    assert cmd.set_baud(500000) == bytes.fromhex("02 00 02 00 20 48 58 08")
    assert cmd.set_baud(38400) == bytes.fromhex("02 00 02 00 20 40 50 08")
    assert cmd.installation_mode() == bytes.fromhex("02 00 0A 00 20 00 53 49 43 4B 5F 4C 4D 53 BE C5")
    assert cmd.stream_range_reflectivity() == bytes.fromhex("02 00 06 00 20 50 01 00 B5 00 68 B6")
    assert cmd.request_config() == bytes.fromhex("02 00 01 00 74 50 12")  # Table 7-109
    assert cmd.request_range_reflectivity() == bytes.fromhex("02 00 05 00 44 01 00 B5 00 68 37")
    assert reply(0xA0, b"\x00") == bytes.fromhex("02 80 03 00 A0 00 10 16 0A")


def test_bad_frames_are_refused_with_the_reason() -> None:
    good = bytes.fromhex("02 80 03 00 A0 00 10 16 0A")
    with pytest.raises(TelegramError, match="CRC"):
        decode(good[:-1] + b"\x0b", is_reply=True)
    with pytest.raises(TelegramError, match="length"):
        decode(good[:-2], is_reply=True)
    with pytest.raises(TelegramError, match="STX"):
        decode(b"\x03" + good[1:], is_reply=True)
    with pytest.raises(ValueError, match="38401"):
        cmd.set_baud(38401)
    with pytest.raises(ValueError, match="8 bytes"):
        cmd.installation_mode(b"short")


@given(st.binary(max_size=1100))
def test_table_crc_equals_the_listing_algorithm(data: bytes) -> None:
    assert crc16(data) == crc16_reference(data)


@given(st.integers(0, 255), st.binary(max_size=300), st.integers(0, 255))
def test_reply_round_trip(command: int, data: bytes, status: int) -> None:
    tel = Telegram(0x80, command, data, status)
    assert decode(tel.encode(), is_reply=True) == tel


def test_error_codes_become_flags_never_distances() -> None:
    codes = [0x1FFF, 0x1FFE, 0x1FFD, 0x1FFB, 0x1FFA, 0x1FF7]
    # bits 13-15 carry field/dazzle flags in mode 00h: they must be masked off first
    words = np.array(codes + [0x1FFF | 0xE000, 0x02BC | 0x2000, 0x1FF6], dtype=np.uint16)
    metres, flags = decode_ranges(words, RangeCoding(0x00, UNIT_CM))
    assert list(flags[:6]) == [RangeFlag.NOT_MEASURABLE, RangeFlag.DAZZLING,
                               RangeFlag.OPERATING_OVERFLOW, RangeFlag.SIGNAL_TO_NOISE,
                               RangeFlag.ERROR_READING_CHANNEL, RangeFlag.MEASURED_VALUE_OVERFLOW]
    assert np.isnan(metres[:7]).all() and flags[6] == RangeFlag.NOT_MEASURABLE
    assert flags[7] == 0 and metres[7] == pytest.approx(7.00)
    assert flags[8] == 0 and metres[8] == pytest.approx(81.82)


def test_wider_modes_and_mm_units() -> None:
    # mode 03h: 14 distance bits; 3FFFh is "no echo", 3FF6h the largest distance
    metres, flags = decode_ranges(np.array([0x3FFF, 0x3FF6, 0xC000 | 1234], np.uint16),
                                  RangeCoding(0x03, UNIT_MM))
    assert flags[0] == RangeFlag.NOT_MEASURABLE and np.isnan(metres[0])
    assert metres[1] == pytest.approx(16.374) and metres[2] == pytest.approx(1.234)
    with pytest.raises(ValueError, match="3Fh"):
        RangeCoding(0x3F, UNIT_CM)


def test_encode_ranges_codes_no_echo_and_overflow() -> None:
    coding = RangeCoding()
    words = encode_ranges(np.array([np.nan, 100.0, 7.25]), coding)
    assert list(words) == [0x1FFF, 0x1FF7, 725]


def test_an_infinite_range_is_overflow_without_a_warning() -> None:
    # A beam that meets nothing (the road scene at pitch 0) is +inf: before, it went through
    # nan_to_num to the largest float and the division overflowed with a RuntimeWarning.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        words = encode_ranges(np.array([np.inf, -np.inf, 1.5]), RangeCoding())
        ranges, _ = road_scan(RoadScene(pitch_deg=0.0), beam_azimuths())
    assert list(words) == [0x1FF7, 0, 150]
    assert np.all(np.isinf(ranges))


def test_config_and_status_round_trip() -> None:
    c = LmsConfig().with_wanted(measuring_mode=0x03, unit=UNIT_MM, realtime_indices=True)
    assert LmsConfig.decode(c.encode()) == c and c.realtime_indices and len(c.encode()) == 34
    s = LmsStatus(baud=38400, operating_mode=0x50, unit=1)
    data = s.encode()
    assert len(data) == 152 and data[115:117] == bytes([0x19, 0x80])  # block B2: 8019h
    assert LmsStatus.decode(data) == s


def test_c4_round_trip_with_indices_and_subrange() -> None:
    coding = RangeCoding()
    ranges = np.linspace(6.0, 12.0, 181)
    ranges[10] = np.nan
    refl = (np.arange(181) * 7 % 256).astype(np.uint8)
    data = rep.encode_range_reflectivity(ranges, refl, coding, 20, 100, indices=(250, 3))
    scan = rep.range_reflectivity(decode(reply(0xC4, data), is_reply=True), coding)
    assert scan.scan_index == 250 and scan.telegram_index == 3
    assert (scan.first, scan.last) == (20, 100)
    np.testing.assert_allclose(scan.ranges_m[~np.isnan(scan.ranges_m)],
                               np.delete(ranges, 10), atol=0.006)
    assert scan.flags[10] == RangeFlag.NOT_MEASURABLE
    assert (scan.reflectivity[19:100] == refl[19:100]).all() and not scan.reflectivity[:19].any()
    full = rep.encode_range_reflectivity(ranges, refl, coding)
    assert len(reply(0xC4, full)) == 559  # Table 10-16: 559 bytes per S14 scan without indices


def test_c4_layout_errors() -> None:
    coding = RangeCoding()
    data = rep.encode_range_reflectivity(np.full(181, 7.0), np.zeros(181), coding)
    with pytest.raises(rep.ReplyError):
        rep.range_reflectivity(Telegram(0x80, 0xC4, data[:-5], 0x10), coding)
    with pytest.raises(rep.ReplyError, match="expected reply C4h"):
        rep.range_reflectivity(Telegram(0x80, 0xB0, data, 0x10), coding)


def test_short_replies_of_the_listing() -> None:
    reset = decode(bytes.fromhex("02 80 02 00 91 10 79 30"), is_reply=True)  # Table 7-7
    refused = decode(bytes.fromhex("02 80 02 00 92 10 7F 33"), is_reply=True)  # Table 7-9
    assert rep.reset_confirmed(reset) and not rep.rejected(reset) and rep.rejected(refused)
    ok = decode(bytes.fromhex("02 80 03 00 A0 00 10 16 0A"), is_reply=True)
    assert rep.mode_switched(ok)
    assert not rep.mode_switched(Telegram(0x80, 0xA0, b"\x01", 0x10))
