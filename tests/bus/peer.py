"""A second process for bus tests: `python -m tests.bus.peer ROLE --connect EP ...`.

It reads commands on stdin ("pause", "resume", "quit") so tests control it without sleeps of
fixed length, and prints "ready" once its endpoints are declared.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time

import msgpack
import numpy as np

from topics.bus import Bus, BusConfig
from topics.messages import CameraFrame, LineFit, LineReport, PhysicalState, RouteLocalization


def report(i: int) -> LineReport:
    return LineReport(stamp=i, source="peer", fits=[
        LineFit(a=0.001 * i, b=0.0, c=-1.8, confidence=0.5, valid_length=20.0)])


def stdin_commands(state: dict[str, bool]) -> None:
    for line in sys.stdin:
        cmd = line.strip()
        if cmd == "pause":
            state["paused"] = True
        elif cmd == "resume":
            state["paused"] = False
        elif cmd == "quit":
            break
    state["quit"] = True


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("role", choices=["publish", "flood", "queryable", "frames"])
    ap.add_argument("--connect", required=True)
    ap.add_argument("--key", default="dex/detect/peer/lines")
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--count", type=int, default=0)
    ap.add_argument("--shm", type=int, default=1)
    args = ap.parse_args()
    bus = Bus(BusConfig(connect=[args.connect], shm=bool(args.shm)))
    state = {"paused": False, "quit": False}
    threading.Thread(target=stdin_commands, args=(state,), daemon=True).start()
    try:
        if args.role == "queryable":
            def answer(q: PhysicalState) -> RouteLocalization:
                return RouteLocalization(stamp=q.stamp, source="peer", segment_id=int(q.heading),
                                         distance_along=q.speed * 2)
            bus.queryable("dex/test/locate", PhysicalState, answer)
            print("ready", flush=True)
            while not state["quit"]:
                time.sleep(0.02)
            return 0
        if args.role == "frames":
            pub = bus.publisher(args.key)
            pub.wait_matched(10.0)
            print("ready", flush=True)
            rng = np.random.default_rng(7)
            for i in range(args.count):
                data = rng.integers(0, 256, (480, 640, 2), dtype=np.uint8)
                data[0, 0, 0] = i % 256
                pub.put(CameraFrame(stamp=i + 1, camera_id="test", encoding="yuyv", width=640,
                                    height=480, sequence=i, data=data))
                time.sleep(1 / args.rate)
            print("done", flush=True)
            while not state["quit"]:
                time.sleep(0.02)
            return 0
        pub = bus.publisher(args.key)
        pub.wait_matched(10.0)
        print("ready", flush=True)
        rng = np.random.default_rng(1)
        i = 0
        while not state["quit"] and (args.count == 0 or i < args.count):
            if state["paused"]:
                time.sleep(0.005)
                continue
            i += 1
            pub.put(report(i))
            if args.role == "flood":
                # Between every two valid messages: random bytes, then valid msgpack of the
                # wrong shape, then a valid envelope whose body violates the schema.
                bus.session.put(args.key, bytes(rng.integers(0, 256, int(rng.integers(0, 200)),
                                                             dtype=np.uint8)))
                bus.session.put(args.key, msgpack.packb({"stamp": "x", "fits": 3}))
                bus.session.put(args.key, msgpack.packb(["dex.LineReport", 1, 0, {"stamp": -5}]))
                bus.session.put(args.key, msgpack.packb(["dex.LineReport", 9, 0, {"stamp": 1}]))
            time.sleep(1 / args.rate)
        print("done", flush=True)
        while not state["quit"]:
            time.sleep(0.02)
        return 0
    finally:
        bus.close()
        os._exit(0)  # do not wait for zenoh's threads at interpreter exit


if __name__ == "__main__":
    sys.exit(main())
