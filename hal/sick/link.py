"""The host's serial port: pyserial, the LMS's four baud rates, and request pacing
(telegram listing 4.1.1 and 4.3)."""

from __future__ import annotations

import contextlib
import termios
import time
from collections.abc import Iterator

import serial

from hal.sick.timing import HOST_GAP_MIN_S, byte_time


@contextlib.contextmanager
def _port_errors() -> Iterator[None]:
    """termios.error is no OSError: pyserial lets it out of a speed change or a flush on a
    port that is gone (an unplugged USB adapter, a closed pty), and the driver's thread died on
    it instead of reconnecting. Here it becomes the SerialException of a lost port."""
    try:
        yield
    except termios.error as exc:
        raise serial.SerialException(f"serial port gone: {exc}") from exc


class SerialLink:
    """A thin wrapper so the driver sees bytes, speeds and one exception type."""

    def __init__(self, path: str, baud: int) -> None:
        self.path = path
        with _port_errors():
            self.port = serial.Serial(path, baudrate=baud, timeout=0.05, write_timeout=1.0,
                                      exclusive=True)
        self.baud = baud

    def set_baud(self, baud: int) -> None:
        # pyserial maps 500000 to termios B500000 on Linux (or a custom divisor elsewhere)
        with _port_errors():
            self.port.baudrate = baud
        self.baud = baud

    def flush_input(self) -> None:
        with _port_errors():
            self.port.reset_input_buffer()

    def write(self, frame: bytes) -> None:
        """Send one request. At 500 kBd bytes would follow each other every 20 us, closer than
        the 55 us the device wants, so they are spaced; slower rates are spaced by the line."""
        with _port_errors():
            self._write(frame)

    def _write(self, frame: bytes) -> None:
        if byte_time(self.baud) >= HOST_GAP_MIN_S:
            self.port.write(frame)
            return
        for i in range(len(frame)):
            self.port.write(frame[i:i + 1])
            until = time.perf_counter() + HOST_GAP_MIN_S
            while time.perf_counter() < until:  # sleep() overshoots; 12 bytes spin < 1 ms
                pass

    def read(self, timeout: float) -> bytes:
        """Whatever arrives within `timeout` (at least one byte, or b'')."""
        with _port_errors():
            self.port.timeout = timeout
            first = self.port.read(1)
            if not first:
                return b""
            waiting = self.port.in_waiting
            return first + self.port.read(waiting) if waiting else first

    def close(self) -> None:
        try:
            self.port.close()
        except (OSError, serial.SerialException, termios.error):
            pass
