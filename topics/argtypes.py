"""argparse types for numbers, shared by every command line of the stack (`dexlaunch`, and the
device tools in `hal` that run on their own), so each says the same thing of the same mistake:
`argument --rate: 'inf' is not a finite number`, exit code 2. Stdlib only: `dexlaunch --help`
stays fast. It lives in `topics` because every package may import `topics`.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any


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
