"""`dexlaunch topics`: list the topics seen on the session, with rates (like `ros2 topic list`)."""

from __future__ import annotations

import argparse

from dexlaunch.commands._args import positive
from dexlaunch.commands._connect import add_connect


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "topics", help="list topics seen on the session, with rates",
        description="Listens to every topic (dex/**) for --duration seconds and prints each key "
                    "seen with its message model, measured rate and the registry's expected rate. "
                    "With --registry, prints the topic table itself without joining a session.",
    )
    add_connect(p)
    p.add_argument("--duration", type=positive, default=2.0, help="seconds to listen (default 2)")
    p.add_argument("--registry", action="store_true", help="print the registry table and exit")
    p.add_argument("--json", action="store_true", help="one JSON object instead of a table")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    import sys
    import threading
    import time
    from collections import Counter

    from topics import registry

    if args.registry:
        rows = [{"key": t.key, "model": t.model.__name__, "rate_hz": t.rate_hz,
                 "timeout_s": t.timeout_s, "logged": t.logged, "ground_truth": t.ground_truth,
                 "description": t.description} for t in registry.TOPICS]
        if args.json:
            print(json.dumps(rows, indent=1))
        else:
            for r in rows:
                print(f"{r['key']:<28} {r['model']:<16} {r['rate_hz']:>6.1f} Hz  "
                      f"timeout {r['timeout_s']:.2f} s  {r['description']}")
        return 0

    from dexlaunch.commands._connect import open_bus

    counts: Counter[str] = Counter()
    nbytes: Counter[str] = Counter()
    lock = threading.Lock()

    def on_sample(sample) -> None:
        with lock:
            k = str(sample.key_expr)
            counts[k] += 1
            nbytes[k] += len(sample.payload)

    bus = open_bus(args)
    try:
        sub = bus.session.declare_subscriber("dex/**", on_sample)
        time.sleep(max(args.duration, 0.1))
        sub.undeclare()
    finally:
        bus.close()
    rows = []
    for key in sorted(counts):
        try:
            spec = registry.lookup(key)
            model, expected = spec.model.__name__, spec.rate_hz
        except registry.UnknownTopic:
            model, expected = "?", 0.0
        rows.append({"key": key, "model": model, "rate_hz": round(counts[key] / args.duration, 2),
                     "expected_hz": expected,
                     "kb_per_s": round(nbytes[key] / args.duration / 1e3, 1)})
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0 if rows else 1
    if not rows:
        # A live session sends statuses at 1 Hz at least: nothing at all means none was reached.
        print(f"error: no messages in {args.duration:g} s on {', '.join(bus.config.connect)}: "
              "is `dexlaunch up` running there (--connect)?", file=sys.stderr)
        return 1
    else:
        print(f"{'topic':<34} {'model':<16} {'rate':>8} {'expected':>9} {'kB/s':>9}")
        for r in rows:
            print(f"{r['key']:<34} {r['model']:<16} {r['rate_hz']:>6.1f}Hz {r['expected_hz']:>7.1f}Hz"
                  f" {r['kb_per_s']:>9.1f}")
    return 0
