"""Option values of the commands: the one argparse type for numbers, times, and the error and
warning lines. Stdlib at import time, so `dexlaunch --help` stays fast (docs/conventions.md
"Command line").

Every number option goes through `number` (topics/argtypes.py, shared with hal's tools), so
each says the same thing of the same mistake: `argument --rate: 'inf' is not a finite number`,
exit code 2 (argparse's usage error).
"""

from __future__ import annotations

import argparse
import sys

from topics.argtypes import count, non_negative, number, positive

__all__ = ["count", "fail", "non_negative", "number", "parse_seconds", "positive", "warn"]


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
