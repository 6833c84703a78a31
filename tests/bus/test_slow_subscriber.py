"""A subscriber whose callback falls behind loses nothing: the publisher waits (congestion
control BLOCK) and the link stays up (topics/bus/config.py RUNTIME).

With all of Zenoh on one thread, the rx task waiting for room in the slow callback's channel held
up the keep-alives; the link then expired after one lease and what was sent meanwhile was lost
silently (in about 1 run of 4 of this test). The publisher is another process, as modules are.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time

from tests.conftest import REPO, free_port
from topics.bus import Bus, BusConfig

N = 2000
CALLBACK_S = 0.005  # 2000 x 5 ms: the callback is about 10 s behind the publisher

PUBLISHER = """
import sys, time
from topics.bus import Bus, BusConfig
from topics.bus.publisher import zenoh_options
bus = Bus(BusConfig(connect=[sys.argv[1]]))
pub = bus.session.declare_publisher("dex/test/slow", **zenoh_options())
deadline = time.monotonic() + 20
while not pub.matching_status.matching and time.monotonic() < deadline:
    time.sleep(0.01)
for _ in range(int(sys.argv[2])):
    pub.put(b"x" * 1500)
print("sent", flush=True)
sys.stdin.readline()  # stay up until the reader is done: closing would drop what is in flight
bus.close()
"""


def test_a_subscriber_that_falls_behind_loses_nothing() -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(listen=[ep]))
    got = 0
    lock = threading.Lock()

    def slow(_sample) -> None:
        nonlocal got
        with lock:
            got += 1
        time.sleep(CALLBACK_S)

    sub = bus.session.declare_subscriber("dex/test/slow", slow)
    proc = subprocess.Popen([sys.executable, "-c", PUBLISHER, ep, str(N)], cwd=REPO,
                            env=dict(os.environ, PYTHONPATH=str(REPO)), stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        last, still, deadline = -1, 0.0, time.monotonic() + 60
        while time.monotonic() < deadline and still < 3.0:  # until done, or no progress for 3 s
            time.sleep(0.25)
            with lock:
                now = got
            if now >= N:
                break
            still = still + 0.25 if now == last else 0.0
            last = now
        assert got == N, f"received {got} of {N}"
    finally:
        assert proc.stdin is not None
        proc.stdin.write("\n")
        proc.stdin.flush()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
        sub.undeclare()
        bus.close()
