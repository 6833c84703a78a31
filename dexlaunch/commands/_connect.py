"""The `--connect` option shared by commands that join a live session (topics, echo, pub, ps).

A command joins as a peer connecting to a launcher's router endpoint: `--connect`, else
$DEX_CONNECT, else Zenoh's default local port.
"""

from __future__ import annotations

import argparse
import os

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


def add_connect(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--connect", action="append", metavar="ENDPOINT",
        help=f"Zenoh endpoint of the session, e.g. {DEFAULT_ENDPOINT} (repeatable; default: "
             f"$DEX_CONNECT or {DEFAULT_ENDPOINT})",
    )


def endpoints(args: argparse.Namespace) -> list[str]:
    if args.connect:
        return list(args.connect)
    env = os.environ.get("DEX_CONNECT")
    return [e for e in (env or DEFAULT_ENDPOINT).split(",") if e]


def open_bus(args: argparse.Namespace):  # -> topics.bus.Bus, imported lazily
    from topics.bus import Bus, BusConfig

    return Bus(BusConfig(mode="peer", listen=["tcp/127.0.0.1:0"], connect=endpoints(args)))
