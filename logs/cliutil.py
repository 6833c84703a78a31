"""Command-line helpers shared by the log commands. Stdlib at import time: `dexlaunch --help`
stays fast (docs/conventions.md "Command line")."""

from __future__ import annotations

import argparse
import math
import sys


def fail(msg: str, code: int = 2) -> int:
    print(f"error: {msg}", file=sys.stderr)
    return code


def warn(msg: str) -> None:
    print(f"warning: {msg}", file=sys.stderr)


def parse_seconds(text: str) -> float:
    """argparse type for `12.5`, `1:02.5` or `1:00:00`."""
    from logs.keys import parse_time

    t = parse_time(text)
    if t is None:
        raise argparse.ArgumentTypeError(f"{text!r} is not a time (seconds, m:ss or h:mm:ss)")
    return t


def _number(text: str, allow_zero: bool) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    if v < 0 or (v == 0 and not allow_zero):
        raise argparse.ArgumentTypeError(f"{text!r} must be {'>=' if allow_zero else '>'} 0")
    return v


def positive(text: str) -> float:
    """argparse type: a number > 0."""
    return _number(text, allow_zero=False)


def non_negative(text: str) -> float:
    """argparse type: a number >= 0."""
    return _number(text, allow_zero=True)
