"""Option values of the commands: the one argparse type for numbers, times, and the error and
warning lines. Stdlib at import time, so `dexlaunch --help` stays fast (docs/conventions.md
"Command line").

Every number option goes through `number`, so each says the same thing of the same mistake:
`argument --rate: 'inf' is not a finite number`, exit code 2 (argparse's usage error).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from typing import Any


def fail(msg: str, code: int = 2) -> int:
    print(f"error: {msg}", file=sys.stderr)
    return code


def warn(msg: str) -> None:
    print(f"warning: {msg}", file=sys.stderr)


def number(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
           integer: bool = False, unit: str = "") -> Callable[[str], Any]:
    """An argparse `type`: a finite number in [lo, hi] (lo excluded with `lo_open`), an int
    with `integer`."""
    unit_s = f" {unit}" if unit else ""

    def parse(text: str) -> Any:
        try:
            value: float = int(text) if integer else float(text)
        except ValueError:
            kind = "a whole number" if integer else "a number"
            raise argparse.ArgumentTypeError(f"{text!r} is not {kind}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
        if lo is not None and (value <= lo if lo_open else value < lo):
            raise argparse.ArgumentTypeError(
                f"{text!r} must be {'>' if lo_open else '>='} {lo:g}{unit_s}")
        if hi is not None and value > hi:
            raise argparse.ArgumentTypeError(f"{text!r} must be <= {hi:g}{unit_s}")
        return value

    parse.__name__ = "number"  # argparse names the type in some messages
    return parse


positive = number(0.0, lo_open=True)  # a number > 0
non_negative = number(0.0)  # a number >= 0
count = number(0, integer=True)  # a whole number >= 0


def parse_seconds(text: str) -> float:
    """argparse type for `12.5`, `1:02.5` or `1:00:00`."""
    from logs.keys import parse_time

    t = parse_time(text)
    if t is None:
        raise argparse.ArgumentTypeError(f"{text!r} is not a time (seconds, m:ss or h:mm:ss)")
    return t
