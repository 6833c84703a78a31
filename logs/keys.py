"""Keys of the playback scroll bar, as a pure function of the bytes a terminal sends (thesis 5.1).

    space          pause / resume            ←/→        seek 1 s back / forward
    shift+←/→      seek 10 s                  ↑/↓        rate x2 / ÷2
    .              step one message (paused)  digits     type a time (s, or m:ss), Enter jumps
    Backspace      edit the typed time        Esc        cancel it          q, Ctrl-C  quit

While a time is being typed, `.` and `:` belong to it instead of stepping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum


class Act(StrEnum):
    TOGGLE_PAUSE = "toggle_pause"
    SEEK = "seek"  # value: seconds, relative
    JUMP = "jump"  # value: seconds from the log start
    FASTER = "faster"
    SLOWER = "slower"
    STEP = "step"
    QUIT = "quit"


@dataclass(frozen=True)
class Action:
    act: Act
    value: float = 0.0


_ESCAPES: dict[bytes, Action] = {
    b"\x1b[C": Action(Act.SEEK, 1.0), b"\x1b[D": Action(Act.SEEK, -1.0),
    b"\x1bOC": Action(Act.SEEK, 1.0), b"\x1bOD": Action(Act.SEEK, -1.0),
    b"\x1b[1;2C": Action(Act.SEEK, 10.0), b"\x1b[1;2D": Action(Act.SEEK, -10.0),
    b"\x1b[A": Action(Act.FASTER), b"\x1b[B": Action(Act.SLOWER),
    b"\x1bOA": Action(Act.FASTER), b"\x1bOB": Action(Act.SLOWER),
}


def parse_time(text: str) -> float | None:
    """Seconds from `12.5`, `1:02.5` or `1:00:00`; None when it is not a time."""
    parts = text.split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        return None
    if len(values) > 3 or any(not math.isfinite(v) or v < 0 for v in values):
        return None
    total = 0.0
    for v in values:
        total = total * 60 + v
    return total


def actions(data: bytes, typed: str = "") -> tuple[list[Action], str]:
    """(actions, typed text afterwards) for the bytes `data`, given the time typed so far."""
    out: list[Action] = []
    i = 0
    while i < len(data):
        if data[i] == 0x1B:
            seq = next((s for s in sorted(_ESCAPES, key=len, reverse=True)
                        if data.startswith(s, i)), None)
            if seq is not None:
                out.append(_ESCAPES[seq])
                i += len(seq)
                continue
            typed = ""  # a lone Esc (or an unknown sequence) cancels the typed time
            i += 1
            while i < len(data) and data[i] in b"[O0123456789;":
                i += 1
            if i < len(data) and 0x40 <= data[i] <= 0x7E and data[i - 1:i] != b"\x1b":
                i += 1
            continue
        ch = chr(data[i])
        i += 1
        if ch.isdigit() or (typed and ch in ".:"):
            typed += ch
        elif ch in "\r\n":
            t = parse_time(typed) if typed else None
            if t is not None:
                out.append(Action(Act.JUMP, t))
            typed = ""
        elif ch in "\x7f\x08":
            typed = typed[:-1]
        elif ch == " ":
            out.append(Action(Act.TOGGLE_PAUSE))
        elif ch == ".":
            out.append(Action(Act.STEP))
        elif ch in "q\x03":
            out.append(Action(Act.QUIT))
    return out, typed
