"""How a command joins a live session: the `--connect` option of topics, echo, pub and ps, and
the bus options of record, play and log.

A command joins as a peer connecting to a launcher's router endpoint: `--connect`, else
$DEX_CONNECT, else Zenoh's default local port. Record, play and log, which also run inside a
session (a manifest's recorder, `dexlaunch attach`), take the launcher's $DEX_BUS first.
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


def add_bus_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(f"bus (default: $DEX_BUS inside a session, else $DEX_CONNECT or {DEFAULT_ENDPOINT})")
    g.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                   help=f"Zenoh endpoint to connect to, e.g. {DEFAULT_ENDPOINT} (repeatable)")
    g.add_argument("--listen", action="append", default=[], metavar="ENDPOINT",
                   help="Zenoh endpoint to listen on (repeatable)")


def bus_from_args(args: argparse.Namespace):  # -> topics.bus.Bus, imported lazily
    """The launcher's bus ($DEX_BUS) when there is one, else a peer connecting as `open_bus`
    does. (Before, without $DEX_BUS and --connect these commands joined nothing: a `dexlaunch
    record` with $DEX_CONNECT set recorded only its own status.)"""
    from topics.bus import ENV_BUS, Bus, BusConfig

    cfg = BusConfig.from_env() if os.environ.get(ENV_BUS) else BusConfig(connect=endpoints(args))
    if args.connect:
        cfg.connect = list(args.connect)
    if args.listen:
        cfg.listen = list(args.listen)
    return Bus(cfg)
