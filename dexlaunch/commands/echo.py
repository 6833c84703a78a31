"""`dexlaunch echo TOPIC`: print the messages of one topic (like `ros2 topic echo`)."""

from __future__ import annotations

import argparse

from dexlaunch.commands._args import count, non_negative
from dexlaunch.commands._connect import add_connect


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "echo", help="print messages of one topic",
        description="Prints each message of TOPIC, decoded and validated against its registry "
                    "model. Arrays longer than 16 items (camera pixels) are summarised. "
                    "TOPIC may hold '*' for one key chunk, e.g. dex/detect/*/lines.",
    )
    p.add_argument("topic", help="key expression, e.g. dex/vehicle/state")
    add_connect(p)
    p.add_argument("--json", action="store_true", help="one JSON object per line")
    p.add_argument("--count", type=count, default=0, help="stop after N messages (0 = no limit)")
    p.add_argument("--timeout", type=non_negative, default=0.0,
                   help="give up after S seconds without a message; exit 1 (0 = wait for ever)")
    p.set_defaults(func=run)


def summarise(value):
    """A message's fields for printing: long arrays summarised, enums by their value."""
    import enum

    import numpy as np

    if isinstance(value, enum.Enum):
        return value.value  # `left`, not <LinePosition.LEFT: 'left'>
    if isinstance(value, np.ndarray):
        if value.size > 16:
            return f"<ndarray {value.dtype} {list(value.shape)} mean={float(value.mean()):.3g}>"
        return value.tolist()
    if isinstance(value, dict):
        return {k: summarise(v) for k, v in value.items()}
    if isinstance(value, list):
        return [summarise(v) for v in value]
    return value


def run(args: argparse.Namespace) -> int:
    import asyncio
    import sys

    from dexlaunch.commands._connect import endpoint_problem, open_bus
    from dexlaunch.jsonsafe import dumps
    from topics import registry

    bad = endpoint_problem(args)
    if bad:
        print(f"error: {bad}", file=sys.stderr)
        return 2
    try:
        spec = registry.lookup(args.topic)
    except registry.UnknownTopic as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    bus = open_bus(args)
    sub = bus.subscriber(args.topic, spec.model, maxlen=100)

    async def loop() -> int:
        n = 0
        while args.count == 0 or n < args.count:
            got = await sub.next_with_key(timeout=args.timeout or None)
            if got is None:
                print(f"no message on {args.topic} for {args.timeout:g} s", file=sys.stderr)
                return 1
            key, msg = got
            body = summarise(msg.model_dump(mode="python"))
            if args.json:
                print(dumps({"topic": key, **body}), flush=True)
            else:
                print(f"--- {key}", flush=True)
                for k, v in body.items():
                    print(f"{k}: {v}", flush=True)
            n += 1
        return 0

    try:
        return asyncio.run(loop())
    finally:
        bus.close()
