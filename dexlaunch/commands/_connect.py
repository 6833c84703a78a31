"""How a command joins a live session: the `--connect` option of topics, echo, pub and ps, and
the bus options of record, play and log.

A command joins as a peer connecting to a launcher's router endpoint: `--connect`, else
$DEX_CONNECT, else Zenoh's default local port. Record, play and log, which also run inside a
session (a manifest's recorder, `dexlaunch attach`), take the launcher's $DEX_BUS first.
"""

from __future__ import annotations

import argparse
import os
import sys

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


def _source(args: argparse.Namespace) -> str:
    return "--connect" if getattr(args, "connect", None) else (
        "$DEX_CONNECT" if os.environ.get("DEX_CONNECT") else "the default endpoint")


def _problem(eps: list[str], where: str, *, allow_any_port: bool) -> str | None:
    from dexlaunch.manifest.model import check_endpoint

    for ep in eps:
        try:
            check_endpoint(ep, allow_any_port=allow_any_port)
        except ValueError as exc:
            return f"{where}: {exc}"
    return None


def endpoint_problem(args: argparse.Namespace) -> str | None:
    """What is wrong with the endpoints this command would dial (named by where they came
    from: --connect, $DEX_CONNECT), for commands that check before doing anything else."""
    return _problem(endpoints(args), _source(args), allow_any_port=False)


def _check(eps: list[str], where: str, *, allow_any_port: bool) -> None:
    """A malformed endpoint is the user's error (exit 2), said before Zenoh sees it."""
    if why := _problem(eps, where, allow_any_port=allow_any_port):
        print(f"error: {why}", file=sys.stderr)
        raise SystemExit(2)


def _open(cfg):  # (topics.bus.BusConfig) -> topics.bus.Bus
    """The session, or exit 1 with what Zenoh refused (a port in use, an unknown host)."""
    import zenoh

    from topics.bus import Bus

    try:
        return Bus(cfg)
    except zenoh.ZError as exc:
        print(f"error: cannot join the bus (listen {', '.join(cfg.listen) or '-'}; connect "
              f"{', '.join(cfg.connect) or '-'}): {exc}", file=sys.stderr)
        raise SystemExit(1) from None


def open_bus(args: argparse.Namespace):  # -> topics.bus.Bus, imported lazily
    from topics.bus import BusConfig

    eps = endpoints(args)
    _check(eps, _source(args), allow_any_port=False)
    return _open(BusConfig(mode="peer", listen=["tcp/127.0.0.1:0"], connect=eps))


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
    from topics.bus import ENV_BUS, BusConfig

    if os.environ.get(ENV_BUS):
        cfg = BusConfig.from_env()
    else:
        eps = endpoints(args)
        _check(eps, _source(args), allow_any_port=False)
        cfg = BusConfig(connect=eps)
    if args.connect:
        _check(args.connect, "--connect", allow_any_port=False)
        cfg.connect = list(args.connect)
    if args.listen:
        _check(args.listen, "--listen", allow_any_port=True)
        cfg.listen = list(args.listen)
    return _open(cfg)
