"""The LMS291-S14 driver: find the device's baud, initialise, configure only when needed, switch
to the wanted baud and stream ranges + reflectivity (thesis 4.3; telegram listing 4.3, 4.5, 6,
7.4, 7.6, 7.15, 7.24, 7.43, 7.46).

Blocking, one thread: `run()` connects, streams and reconnects by itself; `connect()`,
`read()` and `close()` are the pieces for callers that want their own loop.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import serial

from hal.sick import commands as cmd
from hal.sick import replies as rep
from hal.sick.config import LmsConfig
from hal.sick.link import SerialLink
from hal.sick.parser import Handshake, StreamParser
from hal.sick.ranges import UNIT_CM, RangeCoding
from hal.sick.telegram import REPLY_BIT, Telegram
from hal.sick.timing import (
    ACK_MAX_S,
    BAUDS,
    MODE_CHANGE_MAX_S,
    NAK_WAIT_S,
    POWER_ON_BAUD,
    byte_time,
    scan_stride,
)

log = logging.getLogger("hal.sick")


class SickError(Exception):
    """The device did not do what was asked (the port itself is fine)."""


class NoResponse(SickError):
    pass


class Rejected(SickError):
    pass


@dataclass(frozen=True)
class DriverConfig:
    port: str
    baud: int = 500000
    address: int = 0
    password: bytes = cmd.DEFAULT_PASSWORD
    measuring_mode: int = 0x00  # 8 m / 80 m range, fields A, B and dazzle in the top bits
    unit: int = UNIT_CM  # with mode 00h: 1 cm steps up to 81.83 m (the S14 default)
    reflectivity: tuple[int, int] = (1, 181)
    ack_timeout_s: float = 4 * ACK_MAX_S  # the pty and a busy host add their own latency
    reply_timeout_s: float = 0.5
    mode_timeout_s: float = MODE_CHANGE_MAX_S
    retries: int = 3
    reconnect_s: float = 0.5
    stall_s: float = 1.5  # streaming, but no scan for this long: initialise again
    # A laser that has not answered yet may still be coming up (powered with the vehicle; in
    # simulation its emulator starts beside the driver): for this long after `run` starts,
    # until the first connection, a failure is an info line; a warning only after it.
    appear_s: float = 10.0

    def __post_init__(self) -> None:
        if self.baud not in BAUDS:
            raise ValueError(f"baud {self.baud} is not one of the LMS rates {BAUDS}")
        if len(self.password) != 8:
            raise ValueError(f"the LMS password is 8 bytes; {self.password!r} is not")
        RangeCoding(self.measuring_mode, self.unit)  # raises on a mode without distances


@dataclass(frozen=True, slots=True)
class ScanEvent:
    scan: rep.RawScan
    stamp_ns: int  # last byte's arrival minus the telegram's transmission time
    received_ns: int  # when the driver had decoded it
    baud: int


@dataclass
class DriverStats:
    scans: int = 0
    scans_lost: int = 0  # index gaps beyond what the baud rate explains (Table 10-17)
    scans_missed: int = 0  # every index gap, including the line-rate ones
    bad_scans: int = 0  # C4h frames with a valid CRC but an impossible layout
    naks: int = 0
    retries: int = 0
    connects: int = 0
    disconnects: int = 0
    failures: int = 0  # failed connects and dropped streams, each retry counted
    last_error: str = ""
    config_writes: int = 0
    parser: dict[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict[str, object]:
        return dict(self.__dict__)


class SickDriver:
    def __init__(self, config: DriverConfig,
                 clock_ns: Callable[[], int] = time.time_ns) -> None:
        self.config = config
        self.clock_ns = clock_ns
        self.stats = DriverStats()
        self.parser = StreamParser(replies=True, address=config.address)
        self.link: SerialLink | None = None
        self.state = "disconnected"
        self.device_type = ""
        self.device_config: LmsConfig | None = None
        self.coding = RangeCoding(config.measuring_mode, config.unit)
        self._last_index: int | None = None
        self._last_scan_at = 0.0
        self._backlog: list[tuple[Telegram, int]] = []  # scans met while awaiting a reply
        self._quiet_until = 0.0  # before this (monotonic s) a failure is still "not up yet"
        self._warned = False  # whether the current failure reason was logged as a warning

    @property
    def connected(self) -> bool:
        return self.state == "streaming"

    # -- bytes ---------------------------------------------------------------------------
    def _events(self, timeout: float) -> list[tuple[object, int]]:
        """Parsed events with each telegram's last-byte time (ns); raises on a lost port."""
        assert self.link is not None
        missing = self.parser.missing
        if missing > 32:
            # the rest of a telegram is on its way: wait for most of it in one go rather
            # than waking for every few bytes (a scan is 561 bytes)
            time.sleep(min(timeout, (missing - 25) * byte_time(self.link.baud)))
        data = self.link.read(timeout)
        now = self.clock_ns()
        if not data:
            if self.parser.pending:
                self.parser.expire()  # silence mid-telegram: the rest is not coming
            return []
        events = self.parser.feed(data)
        tails = iter(self.parser.last_tail)
        per_byte = int(byte_time(self.link.baud) * 1e9)
        out: list[tuple[object, int]] = []
        for ev in events:
            t = now - next(tails) * per_byte if isinstance(ev, Telegram) else now
            out.append((ev, t))
        return out

    def _transact(self, frame: bytes, expect: int, timeout: float | None = None,
                  retries: int | None = None, ack_timeout: float | None = None) -> Telegram:
        """Send a request and return its reply; retries on silence and NAK (4.3)."""
        assert self.link is not None
        timeout = self.config.reply_timeout_s if timeout is None else timeout
        retries = self.config.retries if retries is None else retries
        ack_timeout = self.config.ack_timeout_s if ack_timeout is None else ack_timeout
        for attempt in range(retries + 1):
            if attempt:
                self.stats.retries += 1
            self.link.write(frame)
            start = time.monotonic()
            deadline = start + ack_timeout
            nak = False
            while not nak and time.monotonic() < deadline:
                events = self._events(min(0.02, max(0.0, deadline - time.monotonic())))
                for i, (ev, t) in enumerate(events):
                    if isinstance(ev, Handshake):
                        if ev.ack:
                            deadline = time.monotonic() + timeout
                        else:
                            nak = True
                            self.stats.naks += 1
                            break
                    elif isinstance(ev, Telegram):
                        if ev.command == expect:
                            # a stream may start right behind the reply, in the same read
                            self._backlog += [(e, et) for e, et in events[i + 1:]
                                              if isinstance(e, Telegram)]
                            return ev
                        if ev.command == rep.REJECTED:
                            raise Rejected(f"the LMS rejected request {frame[4]:02X}h (92h)")
                        if ev.command == rep.RANGE_REFLECTIVITY:
                            self._backlog.append((ev, t))  # stream still running
            if nak:
                time.sleep(NAK_WAIT_S)
        raise NoResponse(f"no reply {expect:02X}h to request {frame[4]:02X}h on "
                         f"{self.config.port} at {self.link.baud} Bd")

    # -- connecting ------------------------------------------------------------------------
    def _set_baud(self, baud: int) -> None:
        assert self.link is not None
        self.link.set_baud(baud)
        time.sleep(0.005)
        self.link.flush_input()
        self.parser.clear()

    def detect_baud(self) -> int:
        """Try each rate with 20h 25h: it stops a stream and gets A0h at the right baud."""
        # wanted first (a warm restart), then power-on, then the likeliest survivors
        order = [self.config.baud] + [b for b in (POWER_ON_BAUD, 500000, 38400, 19200)
                                      if b != self.config.baud]
        for _round in range(2):
            for baud in order:
                self._set_baud(baud)
                try:
                    tel = self._transact(cmd.on_request_mode(self.config.address),
                                         rep.MODE_SWITCHED, timeout=self.config.mode_timeout_s,
                                         retries=1)
                except NoResponse:
                    continue
                if rep.mode_switched(tel):
                    log.info("LMS answers at %d Bd on %s", baud, self.config.port)
                    return baud
        raise NoResponse(f"no LMS answered on {self.config.port} at any of {BAUDS} Bd")

    def connect(self) -> None:
        """Open the port, find the device and start the range + reflectivity stream."""
        cfg = self.config
        self.close(quiet=True)
        self.state = "connecting"
        self.link = SerialLink(cfg.port, POWER_ON_BAUD)
        self.link.flush_input()
        self.parser.clear()
        self._backlog.clear()
        baud = self.detect_baud()
        self.state = "initialising"
        self.device_type = rep.text(self._transact(cmd.request_type(cfg.address), rep.TYPE),
                                    rep.TYPE)
        if "S14" not in self.device_type:
            log.warning("%s reports type %r, not an LMS2xx-S14", cfg.port, self.device_type)
        status = rep.status(self._transact(cmd.request_status(cfg.address), rep.STATUS))
        if status.baud and status.baud != baud:
            log.warning("LMS status says %d Bd but answers at %d Bd", status.baud, baud)
        current = rep.config(self._transact(cmd.request_config(cfg.address), rep.CONFIG))
        wanted = current.with_wanted(measuring_mode=cfg.measuring_mode, unit=cfg.unit,
                                     realtime_indices=True)
        if wanted != current:
            self._write_config(wanted)  # the EEPROM has limited write cycles: only if needed
        self.device_config = wanted
        self.coding = wanted.coding
        if baud != cfg.baud:
            self._switch_baud(cfg.baud)
        first, last = cfg.reflectivity
        self._backlog.clear()  # scans of a stream found running before we took over
        ok = rep.mode_switched(self._transact(
            cmd.stream_range_reflectivity(first, last, cfg.address), rep.MODE_SWITCHED,
            timeout=cfg.mode_timeout_s))
        if not ok:
            raise Rejected("the LMS refused to stream ranges + reflectivity (20h 50h)")
        self._last_index = None
        self._last_scan_at = time.monotonic()
        self.state = "streaming"
        self.stats.connects += 1
        self.stats.last_error = ""  # the next failure is news again
        self._quiet_until = 0.0  # from now on a loss is a warning at once
        log.info("streaming from %s (%s) at %d Bd", cfg.port, self.device_type, cfg.baud)

    def _write_config(self, wanted: LmsConfig) -> None:
        cfg = self.config
        ok = rep.mode_switched(self._transact(
            cmd.installation_mode(cfg.password, cfg.address), rep.MODE_SWITCHED,
            timeout=cfg.mode_timeout_s))
        if not ok:
            raise Rejected("installation mode refused: wrong password?")
        accepted, active = rep.configured(self._transact(
            cmd.configure(wanted, cfg.address), rep.CONFIGURED, timeout=cfg.mode_timeout_s))
        if not accepted or active != wanted:
            raise Rejected("the LMS did not accept the configuration (F7h)")
        self.stats.config_writes += 1
        self._transact(cmd.on_request_mode(cfg.address), rep.MODE_SWITCHED,
                       timeout=cfg.mode_timeout_s)  # leave installation mode
        log.info("wrote the LMS configuration (one EEPROM cycle)")

    def _switch_baud(self, baud: int) -> None:
        """20h 4xh: the A0h comes at the old rate, then both sides change."""
        ok = rep.mode_switched(self._transact(cmd.set_baud(baud, self.config.address),
                                              rep.MODE_SWITCHED,
                                              timeout=self.config.mode_timeout_s))
        if not ok:
            raise Rejected(f"the LMS refused to change to {baud} Bd")
        self._set_baud(baud)
        status = rep.status(self._transact(cmd.request_status(self.config.address), rep.STATUS))
        if status.baud != baud:
            raise SickError(f"after switching, the LMS reports {status.baud} Bd, not {baud}")

    # -- streaming ---------------------------------------------------------------------------
    def read(self, timeout: float = 0.05) -> list[ScanEvent]:
        """Scans that arrived within `timeout`; raises serial.SerialException if the port goes."""
        assert self.link is not None
        telegrams = list(self._backlog)
        self._backlog.clear()
        telegrams += [(ev, t) for ev, t in self._events(timeout) if isinstance(ev, Telegram)]
        out: list[ScanEvent] = []
        baud = self.link.baud
        for tel, last_byte_ns in telegrams:
            if tel.command != rep.RANGE_REFLECTIVITY or not tel.address & REPLY_BIT:
                continue
            try:
                scan = rep.range_reflectivity(tel, self.coding)
            except rep.ReplyError as exc:
                self.stats.bad_scans += 1
                log.debug("bad C4h: %s", exc)
                continue
            self._count(scan)
            size = len(tel.data) + 8  # frame: STX, addr, 2 length, cmd, data, status, 2 CRC
            stamp = last_byte_ns - int(size * byte_time(baud) * 1e9)
            out.append(ScanEvent(scan, stamp, self.clock_ns(), baud))
        self.stats.parser = self.parser.stats.as_dict()
        return out

    def _count(self, scan: rep.RawScan) -> None:
        self.stats.scans += 1
        self._last_scan_at = time.monotonic()
        if scan.scan_index is None:
            return
        if self._last_index is not None:
            gap = (scan.scan_index - self._last_index) & 0xFF
            if gap:
                self.stats.scans_missed += gap - 1
                assert self.link is not None
                self.stats.scans_lost += max(0, gap - scan_stride(self.link.baud))
        self._last_index = scan.scan_index

    def stalled(self) -> bool:
        return self.connected and time.monotonic() - self._last_scan_at > self.config.stall_s

    # -- the loop --------------------------------------------------------------------------
    def run(self, stop: threading.Event, on_scan: Callable[[ScanEvent], None]) -> None:
        """Stream until `stop` is set, reconnecting whenever the port or the device goes away.
        Never raises for device or port trouble."""
        if self.stats.connects == 0:
            self._quiet_until = time.monotonic() + self.config.appear_s
        while not stop.is_set():
            try:
                if not self.connected:
                    self.connect()
                for ev in self.read(0.05):
                    try:
                        on_scan(ev)
                    except Exception:  # a consumer bug must not stop the sensor
                        log.exception("scan consumer failed")
                if self.stalled():
                    raise NoResponse(f"no scan for {self.config.stall_s} s")
            except (serial.SerialException, OSError, SickError, rep.ReplyError) as exc:
                said = self._drop(exc)
                # Say it after the wait: a loss that a stop follows at once is the session
                # ending (in simulation the emulator may go first), not news.
                if stop.wait(self.config.reconnect_s):
                    if said is not None:
                        log.info("stopping; the LMS link had gone: %s", exc)
                elif said is not None:
                    log.log(*said)
        self.close()

    def _drop(self, exc: BaseException) -> tuple[int, str, str, str, float] | None:
        """Close the link after a failure; returns the log record to say about it, if any
        (`log.log(*it)`), for the caller to say once it knows the session goes on."""
        if self.state == "streaming":
            self.stats.disconnects += 1
        # A missing laser fails every reconnect_s: say so when the reason changes, not each time
        # (the camera pump does the same); the count is in the stats.
        self.stats.failures += 1
        reason = str(exc)
        news = reason != self.stats.last_error
        said: tuple[int, str, str, str, float] | None = None
        if time.monotonic() < self._quiet_until:
            if news:
                said = (logging.INFO, "waiting for the LMS on %s: %s; retrying every %g s", self.config.port,
                        reason, self.config.reconnect_s)
                self._warned = False
        elif news or not self._warned:  # news, or the wait for a first answer is over
            said = (logging.WARNING, "LMS on %s: %s; retrying every %g s", self.config.port, reason,
                    self.config.reconnect_s)
            self._warned = True
        self.stats.last_error = reason
        self.close(quiet=True)
        self.state = "disconnected"
        return said

    def close(self, quiet: bool = False) -> None:
        """Stop the stream (20h 25h) if streaming, and close the port."""
        if self.link is None:
            return
        if self.state == "streaming" and not quiet:
            try:
                self._transact(cmd.on_request_mode(self.config.address), rep.MODE_SWITCHED,
                               timeout=self.config.mode_timeout_s, retries=1)
            except (serial.SerialException, OSError) as exc:
                # The port itself is gone (unplugged; in simulation the emulator stopped first
                # at the session's end): nothing is left to stop, so no warning on every shutdown.
                log.info("LMS link gone before its stream could be stopped: %s", exc)
            except SickError as exc:  # the laser is there but did not leave streaming mode
                log.warning("could not stop the LMS stream: %s", exc)
        self.link.close()
        self.link = None
        self.state = "disconnected"

