"""`dexlaunch pub TOPIC MESSAGE`: publish a message given as YAML or JSON (like `ros2 topic pub`)."""

from __future__ import annotations

import argparse

from dexlaunch.commands._connect import add_connect


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "pub", help="publish a message given as YAML or JSON",
        description="Validates MESSAGE (YAML or JSON, e.g. '{latitude: 41.5, longitude: -81.6, "
                    "heading: 90}') against TOPIC's registry model and publishes it. `stamp` "
                    "defaults to now and `source` to 'dexlaunch-pub'. A bad message is refused "
                    "with the field that is wrong, and nothing is sent.",
    )
    p.add_argument("topic", help="concrete key, e.g. dex/vehicle/state")
    p.add_argument("message", help="the message fields as YAML or JSON")
    add_connect(p)
    p.add_argument("--rate", type=float, default=0.0, help="publish at HZ (default: once)")
    p.add_argument("--count", type=int, default=1,
                   help="messages to send (default 1; 0 = until Ctrl-C when --rate is given)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import sys
    import time

    import yaml
    from pydantic import ValidationError

    from topics import registry

    if "*" in args.topic:
        print(f"error: publish to a concrete key, not the pattern {args.topic!r}", file=sys.stderr)
        return 2
    try:
        spec = registry.lookup(args.topic)
    except registry.UnknownTopic as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        fields = yaml.safe_load(args.message)
    except yaml.YAMLError as exc:
        print(f"error: MESSAGE is not YAML/JSON: {exc}", file=sys.stderr)
        return 2
    if not isinstance(fields, dict):
        print(f"error: MESSAGE must be a mapping of fields, not {type(fields).__name__}",
              file=sys.stderr)
        return 2
    fields.setdefault("source", "dexlaunch-pub")
    stamped = "stamp" not in fields
    try:
        msg = spec.model.model_validate({"stamp": time.time_ns(), **fields})
    except ValidationError as exc:
        for err in exc.errors():
            where = ".".join(str(p) for p in err["loc"]) or "(message)"
            print(f"error: {spec.model.__name__} field {where}: {err['msg']} "
                  f"(got {err.get('input')!r})", file=sys.stderr)
        return 2

    from dexlaunch.commands._connect import open_bus

    bus = open_bus(args)
    try:
        pub = bus.publisher(args.topic, spec.model)
        pub.wait_matched(1.0)  # a put before the subscribers are known reaches nobody
        n = 0
        period = 1.0 / args.rate if args.rate > 0 else 0.0
        nxt = time.monotonic()
        while True:
            if stamped:
                msg = msg.model_copy(update={"stamp": time.time_ns()})
            pub.put(msg)
            n += 1
            if (args.count and n >= args.count) or not period:
                break
            nxt += period
            time.sleep(max(0.0, nxt - time.monotonic()))
        time.sleep(0.1)  # flush before the session closes
    finally:
        bus.close()
    print(f"published {n} {spec.model.__name__} on {args.topic}", file=sys.stderr)
    return 0
