"""Checks of the vehicle link's settings, shared by the module parameter models (pydantic
validators) and the command lines (argparse types), so both refuse the same values in the same
words before anything starts; numbers go through topics/argtypes.py, the type the `dexlaunch`
commands use.
"""

from __future__ import annotations

import argparse
import logging
from collections.abc import Callable
from typing import Annotated, NoReturn

from pydantic import AfterValidator, Field

from hal.vehicle.link import parse_addr
from topics.argtypes import number

Lat = Annotated[float, Field(ge=-90.0, le=90.0)]
Lon = Annotated[float, Field(ge=-180.0, le=180.0)]
Heading = Annotated[float, Field(ge=-360.0, le=360.0)]
#: Bounds of a start speed, m/s: well above DEXTER's 15 m/s, well inside the protocol's 100.
MAX_START_SPEED = 60.0


def check_addr(text: str, send: bool = False) -> str:
    """`text` if it is host:port with a resolvable host, else ValueError naming it. Port 0 is
    "a free port" for a socket to bind and "any port" for a peer, but nothing can be sent to it
    (`send`: the kernel refuses such a datagram on every send)."""
    _host, port = parse_addr(text)
    if send and port == 0:
        raise ValueError(f"{text!r}: port 0 cannot be sent to (give the receiver's port, 1..65535)")
    return text


#: host:port fields of the params models, refused when loaded (ValueError naming the value):
#: `dexlaunch check` and the runtime refuse them before anything starts.
AddrField = Annotated[str, AfterValidator(check_addr)]  # a socket to bind (port 0: a free one), a peer
SendAddrField = Annotated[str, AfterValidator(lambda v: check_addr(v, send=True))]  # a receiver


def addr_arg(send: bool = False) -> Callable[[str], str]:
    """argparse `type` for a host:port option."""

    def parse(text: str) -> str:
        try:
            return check_addr(text, send)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = "address"  # argparse names the type in some messages
    return parse


def numbers_arg(*bounds: tuple[str, float, float]) -> Callable[[str], tuple[float, ...]]:
    """argparse `type` for comma-separated numbers, one (name, lo, hi) each: `LAT,LON`."""
    names = ",".join(name for name, _lo, _hi in bounds)

    def parse(text: str) -> tuple[float, ...]:
        parts = text.split(",")
        if len(parts) != len(bounds):
            raise argparse.ArgumentTypeError(f"{text!r}: expected {names}")
        out = []
        for part, (name, lo, hi) in zip(parts, bounds, strict=True):
            try:
                out.append(number(lo, hi)(part.strip()))
            except argparse.ArgumentTypeError as exc:
                raise argparse.ArgumentTypeError(f"{text!r}: {name} {exc}") from None
        return tuple(out)

    parse.__name__ = "numbers"
    return parse


def bind_failed(log: logging.Logger, name: str, listen: str, exc: OSError) -> NoReturn:
    """A module whose socket cannot be bound cannot work: one log line, not a traceback, and
    exit code 1 so the launcher applies its restart policy. SystemExit passes through the
    runtime's teardown and out of asyncio.run; a plain exception would print a traceback."""
    log.error("%s: cannot bind %s: %s", name, listen, exc.strerror or exc)
    raise SystemExit(1)
