"""What `dexlaunch up` shows: a live table on a terminal, plain timestamped lines otherwise."""

from __future__ import annotations

import asyncio
import shutil
import sys
import time
from collections import deque
from typing import TextIO

from dexlaunch.rows import slot_row
from dexlaunch.status_table import render
from dexlaunch.supervisor.slot import Slot


def _stamp() -> str:
    t = time.time()
    return time.strftime("%H:%M:%S", time.localtime(t)) + f".{int(t * 1000) % 1000:03d}"


class PlainReport:
    """One line per event, and every line the modules print, prefixed with the module."""

    def __init__(self, out: TextIO = sys.stdout) -> None:
        self.out = out

    def event(self, slot: Slot | None, text: str) -> None:
        who = f"{slot.spec.computer}/{slot.spec.name}" if slot else "dexlaunch"
        self.out.write(f"{_stamp()} {who}: {text}\n")
        self.out.flush()

    def echo(self, slot: Slot, line: str) -> None:
        self.out.write(f"{slot.spec.name} | {line}\n")
        self.out.flush()

    async def run(self, slots: dict[str, Slot]) -> None:
        await asyncio.Event().wait()


RESULT_LINES = 40  # the last lines kept of each module that ends the session


class TableReport:
    """Redraws the table once a second; module output goes to the log files only, except the
    last lines of a module that ends the session: its result (the simulator's scorecard),
    which `final_lines` gives for printing once the table is gone."""

    def __init__(self, header: str, out: TextIO = sys.stdout) -> None:
        self.out = out
        self.header = header
        self.events: deque[str] = deque(maxlen=8)
        self.results: dict[str, deque[str]] = {}

    def event(self, slot: Slot | None, text: str) -> None:
        who = slot.spec.name if slot else "dexlaunch"
        self.events.append(f"{_stamp()} {who}: {text}")

    def echo(self, slot: Slot, line: str) -> None:
        if slot.spec.ends_session:
            self.results.setdefault(slot.spec.name, deque(maxlen=RESULT_LINES)).append(line)

    def final_lines(self) -> list[str]:
        return [f"{name} | {line}" for name, lines in self.results.items() for line in lines]

    async def run(self, slots: dict[str, Slot]) -> None:
        while True:
            size = shutil.get_terminal_size((120, 40))
            lines = [self.header, *render([slot_row(s) for s in slots.values()], size.columns),
                     "", *self.events]
            # Home, draw, clear the rest: no flicker from clearing the whole screen first.
            self.out.write("\x1b[H" + "\n".join(ln[: size.columns] + "\x1b[K" for ln in lines)
                           + "\x1b[J")
            self.out.flush()
            await asyncio.sleep(1.0)
