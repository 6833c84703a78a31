"""Fixtures: an emulated LMS291-S14 on a real pseudo-terminal, and a raw port onto it."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import serial

from hal.sick.emulator.runner import Emulator
from hal.sick.parser import StreamParser
from hal.sick.telegram import Telegram


@pytest.fixture
def emulator(tmp_path: Path) -> Iterator[Emulator]:
    emu = Emulator(tmp_path / "lms").start()
    try:
        yield emu
    finally:
        emu.stop()


class RawPort:
    """A plain pyserial port and a parser: an independent 'driver' for device tests."""

    def __init__(self, path: Path, baud: int = 9600) -> None:
        self.port = serial.Serial(str(path), baudrate=baud, timeout=0.02)
        self.parser = StreamParser()

    def exchange(self, frame: bytes, wait_s: float = 0.5, until: int | None = None) -> list:
        """Send `frame`; collect events for `wait_s` (or until a telegram `until` arrives)."""
        self.port.write(frame)
        events: list = []
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            events += self.parser.feed(self.port.read(4096))
            if until is not None and any(isinstance(e, Telegram) and e.command == until
                                         for e in events):
                break
        return events

    def close(self) -> None:
        self.port.close()


@pytest.fixture
def raw(emulator: Emulator) -> Iterator[RawPort]:
    port = RawPort(Path(emulator.link_path))
    try:
        yield port
    finally:
        port.close()
