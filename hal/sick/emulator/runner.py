"""The emulator's line: receives requests, paces replies and the scan stream at the modelled
baud rate, and scrambles both directions when host and device speeds differ.

Line model (telegram listing 4.1, 4.3, 10.9, 10.10):
- a byte takes 10 bits; output is released no faster than bytes * 10 / baud seconds;
- when the host's port speed differs from the device's, each side receives garbage;
- a gap of more than 6 ms inside a received telegram makes the device drop it (4.3);
- a request interrupts whatever the device is sending (4.3);
- the mirror turns every 13.32 ms whether or not a scan is sent; the scan counter counts every
  rotation. At 500 kBd every scan is sent; at slower rates the device sends one scan and then
  drops the number Table 10-17 gives for the S14 (44 at 9600, 22 at 19200, 11 at 38400).
"""

from __future__ import annotations

import os
import select
import threading
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from hal.sick import commands as cmd
from hal.sick.emulator.device import LmsDevice, Reaction
from hal.sick.emulator.faults import Faults, apply
from hal.sick.emulator.pty_link import PtyLink
from hal.sick.emulator.scene import RoadScene, ScanSource
from hal.sick.parser import BadFrame, StreamParser
from hal.sick.telegram import Telegram
from hal.sick.timing import (
    HOST_GAP_MAX_S,
    POWER_ON_BAUD,
    SCAN_PERIOD_S,
    byte_time,
    scan_stride,
)

HOST_BUFFER = 64 * 1024
# Output is released in steps of about this long: a USB serial adapter delivers 1 ms frames,
# and finer steps only cost both sides CPU.
PACE_S = 0.001


@dataclass
class EmulatorStats:
    requests: int = 0
    bad_frames: int = 0
    scans_sent: int = 0
    aborted: int = 0  # transmissions cut short by a request
    overrun_bytes: int = 0  # bytes the host did not read fast enough
    garbled_rx: int = 0  # bytes received at the wrong speed
    crc_faults: int = 0
    truncate_faults: int = 0
    garbage_faults: int = 0
    drop_faults: int = 0
    # (monotonic s, bad CRC?) of each frame received, most recent ones
    rx_log: deque[tuple[float, bool]] = field(default_factory=lambda: deque(maxlen=10000))
    # (scan index, damaged?) of the most recent scans put on the line (dropped ones too)
    stream: deque[tuple[int, bool]] = field(default_factory=lambda: deque(maxlen=10000))
    # (scan index, monotonic ns when its last byte was written), if record_last_bytes
    last_bytes: list[tuple[int, int]] = field(default_factory=list)


@dataclass
class _Out:
    not_before: float
    data: bytes
    reaction: Reaction | None = None  # applied once this (its last send) is on the line
    scan: int | None = None


@dataclass
class _State:
    """The line between requests: what is being sent, what waits, where the mirror is."""

    next_scan: float
    parser: StreamParser = field(
        default_factory=lambda: StreamParser(replies=False, report_bad_frames=True))
    queue: deque[_Out] = field(default_factory=deque)
    cur: _Out | None = None
    cur_start: float = 0.0
    cur_off: int = 0
    line_free_at: float = 0.0  # ideal time the last byte of the previous output left
    last_rx: float = 0.0
    scan_index: int = 0  # every rotation, sent or not
    last_sent_scan: int = -(10**9)
    stream_free_at: float = 0.0  # ideal end of the last scan put on the line
    stream_on: bool = False


class Emulator:
    """Run with `start()`/`stop()` (a thread) or `run(stop_event)` (blocking)."""

    def __init__(self, link: str | os.PathLike[str], *, device: LmsDevice | None = None,
                 source: ScanSource | None = None, faults: Faults | None = None,
                 seed: int = 0, record_last_bytes: bool = False) -> None:
        self.link_path = link
        self.device = device or LmsDevice()
        self.source: ScanSource = source or RoadScene()
        self.faults = faults or Faults()
        self.rng = np.random.default_rng(seed)
        self.stats = EmulatorStats()
        self.record_last_bytes = record_last_bytes
        self.link: PtyLink | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()  # guards device state read by tests
        self._held = bytearray()  # written but not yet taken by the pty
        self._power_cycle = threading.Event()

    # -- lifecycle -----------------------------------------------------------------------
    def start(self) -> Emulator:
        self.link = PtyLink(self.link_path)
        self._thread = threading.Thread(target=self._loop, name="sick-emulator", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread:
            self._thread.join(timeout=5)
        if self.link:
            self.link.close()

    def power_cycle(self) -> None:
        """Switch the device off and on: 9600 Bd, on-request mode, stream stopped, then the
        90h message; the configuration (EEPROM) survives. The pty stays open."""
        self._power_cycle.set()

    def run(self, stop: threading.Event) -> None:
        self._stop = stop
        self.link = PtyLink(self.link_path)
        try:
            self._loop()
        finally:
            self.link.close()

    def __enter__(self) -> Emulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- the loop --------------------------------------------------------------------------
    def _loop(self) -> None:
        assert self.link is not None
        st = _State(next_scan=time.monotonic() + SCAN_PERIOD_S)
        # the power-on message (7.3.2); a host that opens the port later flushes it
        st.queue.append(_Out(time.monotonic() + self.device.timing.ack_s,
                             self.device.power_on_message()))
        while not self._stop.is_set():
            now = time.monotonic()
            if self._power_cycle.is_set():
                self._power_cycle.clear()
                self._switch_off_and_on(st, now)
            busy = st.cur is not None or bool(st.queue)
            timeout = PACE_S if busy else max(0.0, min(st.next_scan - now, 0.01))
            ready, _, _ = select.select([self.link.master], [], [], timeout)
            now = time.monotonic()
            host_baud = self.link.host_baud()  # after the wait: the host may have changed it
            if ready:
                self._receive(st, now, host_baud)
            self._turn_mirror(st, now)
            self._transmit(st, now, host_baud)

    def _switch_off_and_on(self, st: _State, now: float) -> None:
        dev = self.device
        with self._lock:
            dev.baud, dev.operating_mode = POWER_ON_BAUD, cmd.MODE_ON_REQUEST
        st.cur, st.stream_on = None, False
        st.queue.clear()
        st.parser.clear()
        st.queue.append(_Out(now + dev.timing.reset_s, dev.power_on_message()))

    def _receive(self, st: _State, now: float, host_baud: int) -> None:
        assert self.link is not None
        try:
            data = os.read(self.link.master, 4096)
        except OSError:  # BlockingIOError included: nothing after all
            return
        if not data:
            return
        if host_baud != self.device.baud:
            self.stats.garbled_rx += len(data)
            data = self.rng.integers(0, 256, len(data), dtype=np.uint8).tobytes()
        if st.parser.pending and now - st.last_rx > HOST_GAP_MAX_S:
            st.parser.expire()  # the device drops a request with a long pause inside (4.3)
        st.last_rx = now
        for ev in st.parser.feed(data):
            if isinstance(ev, Telegram | BadFrame):
                self._react(st, ev, now)

    def _react(self, st: _State, ev: Telegram | BadFrame, now: float) -> None:
        dev = self.device
        if (isinstance(ev, Telegram) and self.faults.request_crc
                and self.rng.random() < self.faults.request_crc):
            ev = BadFrame(ev.address)  # damaged on the line
        self.stats.rx_log.append((now, isinstance(ev, BadFrame)))
        with self._lock:
            if isinstance(ev, BadFrame):
                self.stats.bad_frames += 1
                reaction = dev.on_bad_frame(ev.address)
            else:
                self.stats.requests += 1
                reaction = dev.on_request(ev)
        if ev.address not in (0, dev.address):
            return
        # a request interrupts all transmission (4.3)
        if st.cur is not None:
            self.stats.aborted += 1
            st.cur = None
            st.line_free_at = now
        st.stream_free_at = now
        st.queue.clear()
        if reaction.stream is False:
            st.stream_on = False
        for i, send in enumerate(reaction.sends):
            last = i == len(reaction.sends) - 1
            st.queue.append(_Out(now + send.delay_s, send.data, reaction if last else None))
        if reaction.single_scan:
            index = st.scan_index & 0xFF
            ranges, refl = self.source(index)
            with self._lock:
                frame = dev.scan_telegram(index, ranges, refl, reaction.single_scan)
            st.queue.append(_Out(now + dev.timing.reply_s, frame))

    def _turn_mirror(self, st: _State, now: float) -> None:
        """Every 13.32 ms a scan is complete; stream it if the line is free and the baud
        rate's stride (Table 10-17) allows."""
        dev = self.device
        while now >= st.next_scan:
            st.scan_index += 1
            tick = st.next_scan
            st.next_scan += SCAN_PERIOD_S
            # Busy by the ideal schedule of the stream, so a late loop (a busy host) does
            # not lose a scan the real device would have sent.
            replying = (st.cur is not None and st.cur.scan is None) or any(
                o.scan is None for o in st.queue)
            if (st.stream_on and dev.streaming and not replying and st.stream_free_at <= tick
                    and st.scan_index - st.last_sent_scan >= scan_stride(dev.baud)):
                st.last_sent_scan = st.scan_index
                out = self._scan_out(tick, st.scan_index & 0xFF)
                st.stream_free_at = tick + len(out.data) * byte_time(dev.baud)
                st.queue.append(out)

    def _transmit(self, st: _State, now: float, host_baud: int) -> None:
        """Release the bytes whose 10 bit times have passed since their telegram began."""
        dev = self.device
        if self._held:
            self._write(b"")
        if st.cur is None and st.queue and st.queue[0].not_before <= now:
            st.cur = st.queue.popleft()
            st.cur_start = max(st.cur.not_before, st.line_free_at)
            st.cur_off = 0
        cur = st.cur
        if cur is None:
            return
        byte_s = byte_time(dev.baud)
        due = min(len(cur.data), int((now - st.cur_start) / byte_s))
        if due > st.cur_off:
            chunk = cur.data[st.cur_off:due]
            if host_baud != dev.baud:
                chunk = self.rng.integers(0, 256, len(chunk), dtype=np.uint8).tobytes()
            self._write(chunk)
            st.cur_off = due
        if st.cur_off < len(cur.data):
            return
        st.line_free_at = st.cur_start + len(cur.data) * byte_s
        if cur.scan is not None and self.record_last_bytes:
            self.stats.last_bytes.append((cur.scan, time.monotonic_ns()))
        if cur.reaction is not None:
            if cur.reaction.new_baud:
                dev.baud = cur.reaction.new_baud
            if cur.reaction.stream:
                st.stream_on = True
                st.next_scan = time.monotonic() + SCAN_PERIOD_S
        st.cur = None

    def _scan_out(self, tick: float, index: int) -> _Out:
        ranges, refl = self.source(index)
        with self._lock:
            frame = self.device.scan_telegram(index, ranges, refl)
        data, damage = apply(self.faults, frame, self.rng)
        s = self.stats
        s.scans_sent += 0 if damage.dropped else 1
        s.crc_faults += damage.crc
        s.truncate_faults += damage.truncated
        s.garbage_faults += damage.garbage > 0
        s.drop_faults += damage.dropped
        s.stream.append((index, damage.dropped or damage.crc or damage.truncated))
        return _Out(tick, data, scan=index)

    def _write(self, chunk: bytes) -> None:
        """Put bytes on the pty. What the pty cannot take yet waits in `_held`, up to
        HOST_BUFFER bytes - a host's UART/USB adapter and driver buffers; beyond that the host
        is overrun and the bytes are lost, as on a real line."""
        assert self.link is not None
        if chunk:
            room = HOST_BUFFER - len(self._held)
            if len(chunk) > room:
                self.stats.overrun_bytes += len(chunk) - max(room, 0)
                chunk = chunk[:max(room, 0)]
            self._held += chunk
        while self._held:
            try:
                n = os.write(self.link.master, self._held)
            except BlockingIOError:
                return
            except OSError:
                self._held.clear()
                return
            del self._held[:n]
