"""A publishing process for the log tests: `python -m tests.logs.publisher KIND --connect EP`.

Prints "ready" once its publisher is declared, waits for "go" on stdin (so the test decides
when the recorder has found it), publishes `--count` messages at `--rate`, prints "done" and
waits for "quit". Message i has stamp i (1-based), so a test can check order and gaps.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from tests.logs.conftest import line_report
from topics.bus import Bus, BusConfig
from topics.messages import CameraFrame


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("kind", choices=["lines", "frames"])
    ap.add_argument("--connect", required=True)
    ap.add_argument("--key", default="")
    ap.add_argument("--count", type=int, default=100)
    ap.add_argument("--rate", type=float, default=100.0)
    args = ap.parse_args()
    key = args.key or ("dex/detect/peer/lines" if args.kind == "lines" else "dex/camera/test/frame")
    bus = Bus(BusConfig(connect=[args.connect]))
    try:
        pub = bus.publisher(key)
        pub.wait_matched(10.0)  # the recorders' subscriptions have reached this new session
        print("ready", flush=True)
        if sys.stdin.readline().strip() != "go":
            return 1
        rng = np.random.default_rng(5)
        t_next = time.monotonic()
        for i in range(1, args.count + 1):
            if args.kind == "lines":
                pub.put(line_report(i))
            else:
                data = rng.integers(0, 256, (480, 640, 2), dtype=np.uint8)
                pub.put(CameraFrame(stamp=i, camera_id="test", encoding="yuyv", width=640,
                                    height=480, sequence=i, data=data))
            t_next += 1.0 / args.rate
            time.sleep(max(0.0, t_next - time.monotonic()))
        print("done", flush=True)
        sys.stdin.readline()
        return 0
    finally:
        bus.close()
        os._exit(0)  # do not wait for zenoh's threads at interpreter exit


if __name__ == "__main__":
    sys.exit(main())
