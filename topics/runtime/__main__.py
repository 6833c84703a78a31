"""Run one module as this process: `python -m topics.runtime package.module:Class --name N`.

The launcher starts every module this way; people use it (or `dexlaunch attach`) to run one
module in the foreground. The bus config comes from $DEX_BUS (JSON), or peer defaults.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import logging
import math
import re
import sys
from collections.abc import Callable

from pydantic import ValidationError

from topics.bus import ENV_BUS, Bus, BusConfig
from topics.runtime.entry import EntryError, load_entry
from topics.runtime.module import Module


def _pairs(items: list[str], what: str) -> dict[str, str]:
    """KEY=VALUE options; ValueError names the bad one."""
    out = {}
    for item in items:
        k, sep, v = item.partition("=")
        if not sep or not k:
            raise ValueError(f"--{what} {item!r}: expected KEY=VALUE")
        out[k] = v
    return out


_NAME = re.compile(r"[A-Za-z0-9_.-]+")


def _timeouts(items: list[str]) -> dict[str, float]:
    out = {}
    for k, v in _pairs(items, "timeout").items():
        try:
            s = float(v)
        except ValueError:
            raise ValueError(f"--timeout {k}={v}: {v!r} is not a number of seconds") from None
        if not math.isfinite(s) or s <= 0:
            raise ValueError(f"--timeout {k}={v}: seconds must be a finite number above 0")
        out[k] = s
    return out


def main(argv: list[str] | None = None, mark: Callable[[str], None] | None = None) -> int:
    """`mark(what)`: called at each step of the start-up (dexlaunch's timeline)."""
    mark = mark or (lambda _what: None)
    ap = argparse.ArgumentParser(prog="python -m topics.runtime", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("entry", help="package.module:Class of a topics.runtime.Module subclass")
    ap.add_argument("--name", help="module name on the bus (default: the class name)")
    ap.add_argument("--params", default="{}", help="parameters as JSON")
    ap.add_argument("--computer", default="", help="computer the module runs on")
    ap.add_argument("--remap", action="append", default=[], metavar="FROM=TO")
    ap.add_argument("--timeout", action="append", default=[], metavar="TOPIC=SECONDS")
    ap.add_argument("--restarts", type=int, default=0, help="restarts so far (for the status)")
    ap.add_argument("--nice", type=int, default=0, metavar="N",
                    help="lower this process's CPU priority by N (0-19) before it starts")
    ap.add_argument("--log-level", default="INFO", type=str.upper,
                    choices=["DEBUG", "INFO", "WARNING", "ERROR", "CRITICAL"])
    args = ap.parse_args(argv)
    logging.basicConfig(level=args.log_level,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    try:
        cls = load_entry(args.entry)
    except EntryError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not (isinstance(cls, type) and issubclass(cls, Module)):
        print(f"error: {args.entry} is not a topics.runtime.Module subclass", file=sys.stderr)
        return 2
    try:
        params = cls.Params.model_validate(json.loads(args.params))
    except (json.JSONDecodeError, ValidationError) as exc:
        print(f"error: parameters of {args.entry}: {exc}", file=sys.stderr)
        return 2
    try:
        timeouts = _timeouts(args.timeout)
        remaps = _pairs(args.remap, "remap")
    except ValueError as exc:
        ap.error(str(exc))  # exit 2, with the usage
    if args.name is not None and not _NAME.fullmatch(args.name):
        # It becomes a key chunk (dex/status/<name>): Zenoh refused '/', '?', '#' with a traceback.
        ap.error(f"--name {args.name!r}: use letters, digits, '_', '-' and '.'")
    if args.nice:
        import os

        os.nice(args.nice)  # before the bus: Zenoh's threads inherit it
    mark("entry loaded")
    try:
        config = BusConfig.from_env()
        bus = Bus(config)
    except (ValueError, TypeError) as exc:  # $DEX_BUS not JSON, unknown keys, a bad mode
        print(f"error: ${ENV_BUS}: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - zenoh.ZError: a port in use, no route
        print(f"error: cannot open the bus: {str(exc).split(' at /')[0]}", file=sys.stderr)
        return 1
    mark("session open")
    module = cls(args.name or cls.__name__, params, bus, computer=args.computer,
                 remaps=remaps, timeouts=timeouts, restarts=args.restarts)
    try:
        asyncio.run(module.run())
    finally:
        bus.close()
    return 1 if (module.errors and module.EXIT_ON_ERROR) or module.thread_failed else 0


if __name__ == "__main__":
    sys.exit(main())
