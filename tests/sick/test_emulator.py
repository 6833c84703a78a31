"""The emulated device over a real pseudo-terminal, driven by plain pyserial writes."""

from __future__ import annotations

import time

from hal.sick import commands as cmd
from hal.sick import replies as rep
from hal.sick.config import LmsConfig
from hal.sick.emulator.device import LmsDevice
from hal.sick.emulator.runner import Emulator
from hal.sick.parser import Handshake
from hal.sick.ranges import RangeCoding
from hal.sick.telegram import Telegram, decode, request
from tests.sick.conftest import RawPort


def _tel(events: list, code: int) -> Telegram:
    found = [e for e in events if isinstance(e, Telegram) and e.command == code]
    assert found, f"no {code:02X}h in {events}"
    return found[0]


def test_ack_then_reply_and_the_s14_type(raw: RawPort) -> None:
    events = raw.exchange(cmd.request_type(), until=rep.TYPE)
    assert events[0] == Handshake(True)
    assert rep.text(_tel(events, rep.TYPE), rep.TYPE).startswith("LMS291;S14;X01.27")
    status = rep.status(_tel(raw.exchange(cmd.request_status(), until=rep.STATUS), rep.STATUS))
    assert (status.baud, status.operating_mode, status.scan_angle) == (9600, 0x25, 90)
    assert status.angular_resolution == 50 and status.software_version.startswith("X01.27")


def test_nak_on_bad_crc_and_silence_on_another_address(raw: RawPort) -> None:
    frame = bytearray(cmd.request_status())
    frame[-1] ^= 0xFF
    assert raw.exchange(bytes(frame), wait_s=0.2) == [Handshake(False)]
    assert raw.exchange(request(0x31, b"", address=0x05), wait_s=0.3) == []


def test_variant_switch_is_refused_on_the_s14(raw: RawPort) -> None:
    events = raw.exchange(request(cmd.VARIANT_SWITCH, bytes.fromhex("B4 00 32 00")),
                          until=rep.REJECTED)
    assert events[0] == Handshake(True) and _tel(events, rep.REJECTED)


def test_configuration_needs_installation_mode_and_persists(emulator: Emulator,
                                                            raw: RawPort) -> None:
    new = LmsConfig(availability=0x02)
    assert _tel(raw.exchange(cmd.configure(new), until=rep.REJECTED), rep.REJECTED)
    wrong = raw.exchange(cmd.installation_mode(b"NOT_LMS!"), until=rep.MODE_SWITCHED)
    assert not rep.mode_switched(_tel(wrong, rep.MODE_SWITCHED))
    right = raw.exchange(cmd.installation_mode(), until=rep.MODE_SWITCHED)
    assert rep.mode_switched(_tel(right, rep.MODE_SWITCHED))
    accepted, active = rep.configured(_tel(raw.exchange(cmd.configure(new), until=rep.CONFIGURED),
                                           rep.CONFIGURED))
    assert accepted and active == new and emulator.device.eeprom_writes == 1
    raw.exchange(cmd.on_request_mode(), until=rep.MODE_SWITCHED)
    stored = rep.config(_tel(raw.exchange(cmd.request_config(), until=rep.CONFIG), rep.CONFIG))
    assert stored == new


def test_baud_change_after_the_reply_and_garbage_at_the_wrong_speed(raw: RawPort) -> None:
    events = raw.exchange(cmd.set_baud(38400), until=rep.MODE_SWITCHED)
    assert rep.mode_switched(_tel(events, rep.MODE_SWITCHED))  # A0h still at 9600
    time.sleep(0.05)
    # host still at 9600: the device hears garbage and stays silent
    assert not [e for e in raw.exchange(cmd.request_status(), wait_s=0.3)
                if isinstance(e, Telegram)]
    raw.port.baudrate = 38400
    status = rep.status(_tel(raw.exchange(cmd.request_status(), until=rep.STATUS), rep.STATUS))
    assert status.baud == 38400


def test_stream_is_paced_and_stops_on_request(emulator: Emulator, raw: RawPort) -> None:
    raw.exchange(cmd.set_baud(500000), until=rep.MODE_SWITCHED)
    time.sleep(0.05)
    raw.port.baudrate = 500000
    raw.exchange(cmd.stream_range_reflectivity(), until=rep.MODE_SWITCHED)
    start = time.monotonic()
    events = raw.exchange(b"", wait_s=0.6)
    took = time.monotonic() - start
    scans = [e for e in events if isinstance(e, Telegram) and e.command == rep.RANGE_REFLECTIVITY]
    # 75 scans/s at most: a line-rate model cannot deliver more than 0.6 s worth (+1 in flight)
    assert 10 <= len(scans) <= took / 0.01332 + 2
    stop = raw.exchange(cmd.on_request_mode(), until=rep.MODE_SWITCHED)
    assert rep.mode_switched(_tel(stop, rep.MODE_SWITCHED))
    assert not [e for e in raw.exchange(b"", wait_s=0.2) if isinstance(e, Telegram)]


def test_one_scan_on_request_with_its_own_subrange(raw: RawPort) -> None:
    events = raw.exchange(cmd.request_range_reflectivity(10, 20), until=rep.RANGE_REFLECTIVITY)
    assert events[0] == Handshake(True)
    scan = rep.range_reflectivity(_tel(events, rep.RANGE_REFLECTIVITY), RangeCoding())
    assert (scan.first, scan.last) == (10, 20) and scan.scan_index is None
    assert scan.reflectivity[9:20].any() and not scan.reflectivity[20:].any()
    bad = raw.exchange(cmd.request_range_reflectivity(20, 10), until=rep.REJECTED)
    assert _tel(bad, rep.REJECTED)


def test_power_on_message() -> None:
    tel = decode(LmsDevice().power_on_message(), is_reply=True)
    assert tel.command == rep.POWER_ON and rep.text(tel, rep.POWER_ON).startswith("LMS291;S14")
