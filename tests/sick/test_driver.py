"""The driver against the emulator over real pseudo-terminals (and a real emulator process)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hal.sick.driver import DriverConfig, ScanEvent, SickDriver
from hal.sick.emulator.device import LmsDevice, Timing
from hal.sick.emulator.faults import Faults
from hal.sick.emulator.runner import Emulator
from hal.sick.emulator.scene import RoadScene
from tests.conftest import REPO


def _wait(cond: Callable[[], bool], timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.02)


def _collect(drv: SickDriver, seconds: float) -> list[ScanEvent]:
    out: list[ScanEvent] = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        out += drv.read(0.05)
    return out


def test_power_up_38400_then_500000_stream_and_stop(tmp_path: Path) -> None:
    with Emulator(tmp_path / "lms") as emu:
        drv = SickDriver(DriverConfig(port=str(tmp_path / "lms"), baud=38400))
        drv.connect()  # finds the device at its power-on 9600, configures, switches
        assert emu.device.baud == 38400 and emu.device.eeprom_writes == 1
        slow = _collect(drv, 0.8)
        assert len(slow) >= 3
        gaps = {(b.scan.scan_index - a.scan.scan_index) & 0xFF for a, b in zip(slow, slow[1:], strict=False)}
        assert gaps == {12}  # Table 10-17: 11 scans lost between two sent at 38400 Bd
        drv.close()
        assert emu.device.operating_mode == 0x25  # stopped with 20h 25h

        fast = SickDriver(DriverConfig(port=str(tmp_path / "lms"), baud=500000))
        fast.connect()  # finds it at 38400 this time; configuration already right
        assert emu.device.baud == 500000 and emu.device.eeprom_writes == 1
        assert fast.stats.config_writes == 0
        scans = _collect(fast, 1.0)
        fast.close()
    assert len(scans) >= 50 and fast.stats.scans_lost == 0
    scene = RoadScene()
    for ev in scans[:5]:
        want, refl = scene(ev.scan.scan_index)
        np.testing.assert_allclose(ev.scan.ranges_m, want, atol=0.0051)
        assert (ev.scan.reflectivity == refl).all()
    # over the whole run the stamps advance one scan period per scan index (single stamps
    # jitter with the host's read timing)
    steps = np.diff([ev.scan.scan_index for ev in scans]) % 256
    span_s = (scans[-1].stamp_ns - scans[0].stamp_ns) / 1e9
    assert abs(span_s / steps.sum() - 0.01332) < 0.0015
    assert all(ev.stamp_ns < ev.received_ns for ev in scans)


def test_slow_mode_changes_and_a_wrong_password(tmp_path: Path) -> None:
    device = LmsDevice(timing=replace(Timing(), mode_change_s=0.7))
    with Emulator(tmp_path / "lms", device=device):
        drv = SickDriver(DriverConfig(port=str(tmp_path / "lms"), baud=9600))
        drv.connect()  # each 20h reply takes 0.7 s; the driver allows up to 3 s
        assert drv.connected and len(_collect(drv, 0.8)) >= 1
        drv.close()
    with Emulator(tmp_path / "lms2", device=LmsDevice(password=b"OTHERPWD")):
        bad = SickDriver(DriverConfig(port=str(tmp_path / "lms2"), baud=9600))
        with pytest.raises(Exception, match="password"):
            bad.connect()
        bad.close()


def test_faults_lose_only_the_damaged_scans(tmp_path: Path) -> None:
    faults = Faults(crc=0.01, truncate=0.01, garbage=0.05)
    with Emulator(tmp_path / "lms", faults=faults, seed=3) as emu:
        drv = SickDriver(DriverConfig(port=str(tmp_path / "lms"), baud=500000))
        stop = threading.Event()
        got: list[ScanEvent] = []
        errors: list[BaseException] = []

        def run() -> None:
            try:
                drv.run(stop, got.append)
            except BaseException as exc:  # the driver must never raise
                errors.append(exc)

        th = threading.Thread(target=run, daemon=True)
        th.start()
        _wait(lambda: emu.stats.crc_faults >= 1 and emu.stats.truncate_faults >= 1
              and emu.stats.garbage_faults >= 3, 20, "at least one fault of each kind")
        time.sleep(0.3)  # faults are counted when a scan is queued: let the last one arrive
        stop.set()
        th.join(10)
    assert not errors and not th.is_alive()
    p = drv.stats.parser
    assert p["crc_errors"] >= 1 and p["truncated"] >= 1 and p["garbage_bytes"] >= 1
    # The driver's scans are exactly the intact ones the emulator sent, in order, from its
    # first to its last (a busy host may still have had a backlog to read when stopped).
    stream = list(emu.stats.stream)
    received = [ev.scan.scan_index for ev in got]
    assert len(received) >= 50
    start = next(i for i, (idx, bad) in enumerate(stream) if idx == received[0] and not bad)
    end = start
    for _ in range(len(received) - 1):
        end += 1
        while stream[end][1]:
            end += 1
    window = stream[start:end + 1]
    assert [idx for idx, bad in window if not bad] == received
    damaged_in_window = sum(bad for _idx, bad in window)
    assert damaged_in_window >= 1 and drv.stats.scans_lost == damaged_in_window
    assert drv.stats.disconnects == 0


def _start_emulator(link: Path) -> subprocess.Popen[bytes]:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen([sys.executable, "-m", "dexlaunch", "sick-emulator", "--link",
                             str(link)], env=env, stderr=subprocess.PIPE)
    _wait(link.exists, 15, f"the emulator's symlink {link}")
    return proc


def _end(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


def test_disconnect_and_reconnect_by_itself(tmp_path: Path) -> None:
    link = tmp_path / "lms"
    proc = _start_emulator(link)
    drv = SickDriver(DriverConfig(port=str(link), baud=500000, reconnect_s=0.2))
    stop = threading.Event()
    count = [0]
    th = threading.Thread(target=drv.run, args=(stop, lambda ev: count.__setitem__(0, count[0] + 1)),
                          daemon=True)
    th.start()
    try:
        _wait(lambda: drv.connected and count[0] > 10, 20, "streaming from the first emulator")
        _end(proc)
        assert proc.returncode == 0
        _wait(lambda: drv.state == "disconnected", 5, "the driver to report disconnected")
        assert not link.exists()
        before = count[0]
        proc = _start_emulator(link)
        _wait(lambda: drv.connected and count[0] > before + 10, 20, "streaming again")
        assert drv.stats.connects == 2 and drv.stats.disconnects == 1
    finally:
        stop.set()
        th.join(10)
        _end(proc)
    assert not th.is_alive()


def test_nak_is_retried_after_30_ms(tmp_path: Path) -> None:
    with Emulator(tmp_path / "lms", faults=Faults(request_crc=0.3), seed=1) as emu:
        drv = SickDriver(DriverConfig(port=str(tmp_path / "lms"), baud=500000, retries=6))
        drv.connect()
        assert len(_collect(drv, 0.3)) >= 5
        drv.close()
    log = list(emu.stats.rx_log)
    naks = [i for i, (_t, bad) in enumerate(log) if bad]
    assert naks and drv.stats.naks >= len(naks) - 1  # the last may be the closing 20h 25h
    for i in naks:
        if i + 1 < len(log):
            assert log[i + 1][0] - log[i][0] >= 0.030  # listing 4.3: wait >= 30 ms after NAK


def test_power_cycle_mid_stream_is_survived(tmp_path: Path) -> None:
    with Emulator(tmp_path / "lms") as emu:
        drv = SickDriver(DriverConfig(port=str(tmp_path / "lms"), baud=500000, stall_s=0.5))
        stop = threading.Event()
        th = threading.Thread(target=drv.run, args=(stop, lambda ev: None), daemon=True)
        th.start()
        try:
            _wait(lambda: drv.connected and drv.stats.scans > 10, 15, "streaming")
            emu.power_cycle()  # back to 9600, silent: the driver notices the stall
            _wait(lambda: drv.stats.connects == 2 and drv.connected, 15, "streaming again")
            before = drv.stats.scans
            _wait(lambda: drv.stats.scans > before + 10, 5, "scans after the power cycle")
            assert emu.device.baud == 500000 and emu.device.eeprom_writes == 1
            assert drv.stats.disconnects == 1
        finally:
            stop.set()
            th.join(10)


def test_a_missing_laser_is_reported_once_not_every_retry(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    link = tmp_path / "lms"
    drv = SickDriver(DriverConfig(port=str(link), baud=500000, reconnect_s=0.02, appear_s=0.5))
    stop = threading.Event()
    th = threading.Thread(target=drv.run, args=(stop, lambda ev: None), daemon=True)
    caplog.set_level("INFO", logger="hal.sick")
    t0 = time.time()  # the clock of LogRecord.created
    th.start()
    proc = None
    try:
        def reported() -> list:
            return [r for r in caplog.records if str(link) in r.getMessage()]

        _wait(lambda: any(r.levelname == "WARNING" for r in reported()), 10, "the missing laser's warning")
        n = drv.stats.failures
        _wait(lambda: drv.stats.failures >= n + 10, 10, "ten more failed connects")
        # While it may still be coming up (appear_s) one info line; after it one warning; and
        # none for each of the retries.
        recs = reported()
        assert [r.levelname for r in recs] == ["INFO", "WARNING"], [r.getMessage() for r in recs]
        assert "waiting for the LMS" in recs[0].getMessage()
        assert recs[1].created - t0 >= 0.5
        assert "retrying every 0.02 s" in recs[1].getMessage()
        proc = _start_emulator(link)
        _wait(lambda: drv.connected, 20, "streaming once the laser appears")
        assert drv.stats.last_error == ""
        caplog.clear()
        f0 = drv.stats.failures
        _end(proc)
        _wait(lambda: drv.stats.failures > f0 and not drv.connected and not link.exists(), 10, "the loss")
        n = drv.stats.failures
        _wait(lambda: drv.stats.failures >= n + 5, 10, "more failed reconnects")
        # The loss and each new reason after it are news; the retries that repeat one are not.
        lost = [r.getMessage() for r in caplog.records if "LMS on" in r.getMessage()]
        assert lost and all(a != b for a, b in zip(lost, lost[1:], strict=False)), lost
        assert len(lost) < drv.stats.failures - f0, (lost, drv.stats.failures - f0)
    finally:
        stop.set()
        th.join(10)
        if proc is not None:
            _end(proc)
    assert not th.is_alive()


def test_close_after_the_laser_is_gone_is_not_a_warning(tmp_path: Path,
                                                        caplog: pytest.LogCaptureFixture) -> None:
    """The end of a simulated session: the emulator stops before the driver, so the driver's
    stop command meets a closed port. Nothing is left to stop: an info line, not a warning."""
    caplog.set_level("INFO", logger="hal.sick")
    with Emulator(tmp_path / "lms") as emu:
        drv = SickDriver(DriverConfig(port=str(tmp_path / "lms"), baud=500000))
        drv.connect()
        assert len(_collect(drv, 0.3)) > 5 and emu.device.operating_mode != 0x25
    drv.close()
    msgs = [(r.levelname, r.getMessage()) for r in caplog.records if "stream" in r.getMessage()]
    assert any(lvl == "INFO" and "gone" in m for lvl, m in msgs), msgs
    assert not any(lvl == "WARNING" for lvl, _ in msgs), msgs
    assert drv.link is None and drv.state == "disconnected"


def test_a_loss_that_a_stop_follows_is_not_a_warning(tmp_path: Path,
                                                     caplog: pytest.LogCaptureFixture) -> None:
    """The end of a simulated session: the emulator goes a moment before the driver is told to
    stop. The lost link is not news then: an info line, no warning."""
    caplog.set_level("INFO", logger="hal.sick")
    stop = threading.Event()
    drv = SickDriver(DriverConfig(port=str(tmp_path / "lms"), baud=500000, reconnect_s=0.5))
    th = threading.Thread(target=drv.run, args=(stop, lambda ev: None), daemon=True)
    with Emulator(tmp_path / "lms"):
        th.start()
        _wait(lambda: drv.connected and drv.stats.scans > 10, 20, "streaming")
    time.sleep(0.05)  # the loss is seen first
    stop.set()
    th.join(10)
    assert not th.is_alive()
    msgs = [(r.levelname, r.getMessage()) for r in caplog.records if "LMS" in r.getMessage()]
    assert not any(lvl == "WARNING" for lvl, _ in msgs), msgs
    # ("gone" when the stop came before the driver saw the loss: the stop command then fails)
    assert any(lvl == "INFO" and ("stopping" in m or "gone" in m) for lvl, m in msgs), msgs


def test_a_port_gone_during_a_flush_is_a_lost_port_not_a_dead_thread() -> None:
    # pyserial lets termios.error (no OSError) out of reset_input_buffer on a port that is
    # gone; the driver thread, which handles SerialException and OSError, died on it for good
    # when the LMS's pty closed right after a speed change.
    import os
    import pty

    import serial

    from hal.sick.link import SerialLink

    master, slave = pty.openpty()
    link = SerialLink(os.ttyname(slave), 9600)
    try:
        os.close(master)
        os.close(slave)
        with pytest.raises(serial.SerialException, match="gone"):
            link.flush_input()
    finally:
        link.close()
