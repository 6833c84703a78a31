"""`dexlaunch pub TOPIC MESSAGE`: publish a message given as YAML or JSON (like `ros2 topic pub`)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from dexlaunch.commands._args import count, fail, non_negative
from dexlaunch.commands._connect import add_connect

#: How long to wait for the session to learn of a subscriber before the first message.
MATCH_WAIT_S = 1.0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "pub", help="publish a message given as YAML or JSON",
        description="Validates MESSAGE (YAML or JSON, e.g. '{latitude: 41.5, longitude: -81.6, "
                    "heading: 90}') against TOPIC's registry model and publishes it. `stamp` "
                    "defaults to now and `source` to 'dexlaunch-pub'. A bad message (a wrong "
                    "value, a field the model does not have, a key given twice) is refused with "
                    "the field that is wrong, and nothing is sent. When no subscriber of TOPIC "
                    f"is reached within {MATCH_WAIT_S:g} s it says so and exits 1.",
    )
    p.add_argument("topic", help="concrete key, e.g. dex/vehicle/state")
    p.add_argument("message", help="the message fields as YAML or JSON")
    add_connect(p)
    p.add_argument("--rate", type=non_negative, default=0.0,
                   help="publish at HZ (default: the --count messages back to back)")
    p.add_argument("--count", type=count, default=1,
                   help="messages to send (default 1; 0 = until Ctrl-C when --rate is given)")
    p.set_defaults(func=run)


def unknown_fields(obj: Any, data: Any, path: tuple[Any, ...] = ()) -> list[tuple[str, type]]:
    """Keys of `data` (the input) that the validated `obj` has no field for, at any depth: the
    models ignore extra fields (an old reader accepts a newer minor version), but a person
    typing a message wants to hear of a typo. Each is (dotted path, the model it is not in)."""
    from pydantic import BaseModel

    out: list[tuple[str, type]] = []
    if isinstance(obj, BaseModel) and isinstance(data, dict):
        fields = type(obj).model_fields
        for k, v in data.items():
            if k not in fields:
                out.append((".".join(str(p) for p in (*path, k)), type(obj)))
            else:
                out += unknown_fields(getattr(obj, k), v, (*path, k))
    elif isinstance(obj, (list, tuple)) and isinstance(data, list):
        for i, (o, d) in enumerate(zip(obj, data, strict=False)):
            out += unknown_fields(o, d, (*path, i))
    elif isinstance(obj, dict) and isinstance(data, dict):
        for k, v in data.items():
            if k in obj:
                out += unknown_fields(obj[k], v, (*path, k))
    return out


def too_big(obj: Any, path: tuple[Any, ...] = ()) -> list[tuple[str, int]]:
    """Integers the wire (msgpack: int64 or uint64) cannot carry, with their field."""
    from pydantic import BaseModel

    if isinstance(obj, bool):
        return []
    if isinstance(obj, int):
        return [] if -(2**63) <= obj < 2**64 else [(".".join(map(str, path)), obj)]
    if isinstance(obj, BaseModel):
        return [b for k in type(obj).model_fields for b in too_big(getattr(obj, k), (*path, k))]
    if isinstance(obj, (list, tuple)):
        return [b for i, v in enumerate(obj) for b in too_big(v, (*path, i))]
    if isinstance(obj, dict):
        return [b for k, v in obj.items() for b in too_big(v, (*path, k))]
    return []


def parse_fields(text: str) -> Any:
    """MESSAGE as YAML, refusing a key given twice (PyYAML keeps the last one silently) and
    aliases that recurse or expand too far (yaml.MarkedYAMLError, with the line)."""
    import yaml

    from topics.yamlcheck import construct, yaml_problem

    root = yaml.compose(text, Loader=yaml.SafeLoader)
    if bad := yaml_problem(root):
        raise yaml.MarkedYAMLError(
            problem=bad.message,
            problem_mark=yaml.Mark("MESSAGE", 0, bad.line - 1, bad.column - 1, None, None))
    return construct(root)


def run(args: argparse.Namespace) -> int:
    import time

    import yaml
    from pydantic import ValidationError

    from topics import registry

    if args.count == 0 and not args.rate:
        return fail("--count 0 (until Ctrl-C) needs --rate")
    from dexlaunch.commands._connect import endpoint_problem

    bad_ep = endpoint_problem(args)
    if bad_ep:
        return fail(bad_ep)
    if "*" in args.topic:
        return fail(f"publish to a concrete key, not the pattern {args.topic!r}")
    try:
        spec = registry.lookup(args.topic)
    except registry.UnknownTopic as exc:
        return fail(str(exc))
    try:
        fields = parse_fields(args.message)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f" line {mark.line + 1} column {mark.column + 1}" if mark else ""
        return fail(f"MESSAGE{where}: {exc.problem or exc}")
    except (yaml.YAMLError, RecursionError) as exc:
        return fail(f"MESSAGE is not YAML/JSON: {exc}")
    if not isinstance(fields, dict):
        return fail(f"MESSAGE must be a mapping of fields, not {type(fields).__name__}")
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
    except RecursionError:
        return fail("MESSAGE holds a value that contains itself (a recursive alias)")
    extra = unknown_fields(msg, fields)
    for name, model in extra:
        print(f"error: {spec.model.__name__} field {name}: unknown field (the fields of "
              f"{model.__name__}: {', '.join(model.model_fields)})", file=sys.stderr)
    if extra:
        return 2
    for name, value in too_big(msg):
        print(f"error: {spec.model.__name__} field {name}: too large for the wire (64-bit "
              f"integers) (got {value})", file=sys.stderr)
    if too_big(msg):
        return 2

    from dexlaunch.commands._connect import endpoints, open_bus

    where = ", ".join(endpoints(args))
    bus = open_bus(args)
    reached = False
    n = 0
    try:
        pub = bus.publisher(args.topic, spec.model)
        # A put before the subscribers are known reaches nobody.
        reached = pub.wait_matched(MATCH_WAIT_S)
        if reached or args.rate:  # at a rate, a subscriber that comes later still gets some
            period = 1.0 / args.rate if args.rate else 0.0
            nxt = time.monotonic()
            while True:
                if stamped:
                    msg = msg.model_copy(update={"stamp": time.time_ns()})
                pub.put(msg)
                n += 1
                reached = reached or pub.matched
                if args.count and n >= args.count:
                    break
                if period:
                    nxt += period
                    time.sleep(max(0.0, nxt - time.monotonic()))
            time.sleep(0.1)  # flush before the session closes
    except KeyboardInterrupt:
        pass
    finally:
        bus.close()
    if not reached:
        print(f"warning: no subscriber of {args.topic} was reached on {where} within "
              f"{MATCH_WAIT_S:g} s; {n} sent", file=sys.stderr)
        return 1
    print(f"published {n} {spec.model.__name__} on {args.topic}", file=sys.stderr)
    return 0
