"""A frozen module is seen gone within about a second (the launch issue's "Topology"), through
its liveliness token and the bus's 1 s lease (topics/bus/config.py), with real processes."""

from __future__ import annotations

import json
import os
import signal
import threading
import time

from tests.bus.test_runtime import start_module
from tests.conftest import wait_until
from topics.runtime import alive_key

# The lease is 1 s with a keep-alive every 0.5 s, so a silent peer is dropped 0.5-1.0 s after
# its last keep-alive (measured 0.5-0.9 s); the rest is margin for a loaded machine.
SEEN_GONE_WITHIN_S = 1.6


def test_a_frozen_module_is_seen_gone_within_about_a_second(hub) -> None:
    bus, ep = hub
    key = alive_key("pcA", "frozen")
    events: list[tuple[float, str]] = []
    lock = threading.Lock()

    def on_alive(sample) -> None:
        if str(sample.key_expr) == key:
            with lock:
                events.append((time.monotonic(), str(sample.kind)))

    sub = bus.session.liveliness().declare_subscriber("dex/alive/**", on_alive, history=True)
    proc = start_module(ep, "--name", "frozen", "--computer", "pcA", "--params",
                        json.dumps({"rate_hz": 10}))

    def last_kind() -> str:
        with lock:
            return events[-1][1] if events else ""

    try:
        assert wait_until(lambda: last_kind().endswith("PUT"), 15), "the module never went live"
        time.sleep(0.7)  # off the keep-alive's phase: the lease counts from its last one
        os.kill(proc.pid, signal.SIGSTOP)
        frozen_at = time.monotonic()
        assert wait_until(lambda: last_kind().endswith("DELETE"), 5), "still live after 5 s"
        with lock:
            gone_at = events[-1][0]
        assert gone_at - frozen_at < SEEN_GONE_WITHIN_S, f"seen gone after {gone_at - frozen_at:.2f} s"
        # Thawed, it links again and its token is back: a freeze is not a death.
        os.kill(proc.pid, signal.SIGCONT)
        assert wait_until(lambda: last_kind().endswith("PUT"), 10), "its token did not come back"
        assert proc.poll() is None
    finally:
        os.kill(proc.pid, signal.SIGCONT)
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except Exception:  # noqa: BLE001 - whatever happened, leave no process behind
            proc.kill()
            proc.wait(timeout=10)
        sub.undeclare()
