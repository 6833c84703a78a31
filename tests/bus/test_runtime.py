"""The module runtime as a real process: status, liveliness, inputs, remaps, clean SIGTERM."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from tests.conftest import REPO, wait_until
from topics.bus import ENV_BUS, BusConfig
from topics.messages import LineReport, ModuleState, RoadContext
from topics.runtime import alive_key


def start_module(ep: str, *extra: str, entry: str = "Ticker") -> subprocess.Popen[str]:
    """A module of tests/bus/sample_modules.py as a real process on the hub."""
    env = dict(os.environ)
    env[ENV_BUS] = BusConfig(connect=[ep]).to_json()
    return subprocess.Popen(
        [sys.executable, "-m", "topics.runtime", f"tests.bus.sample_modules:{entry}", *extra],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )




def test_module_process_status_liveliness_and_sigterm(hub) -> None:
    bus, ep = hub
    seen: dict[str, str] = {}

    def on_alive(sample) -> None:
        seen[str(sample.key_expr)] = str(sample.kind)

    bus.session.liveliness().declare_subscriber("dex/alive/**", on_alive, history=True)
    status = bus.latest("dex/status/tick", timeout=5.0)
    lines = bus.latest("dex/detect/ticker/lines", timeout=1.0)
    ctx_pub = bus.publisher("dex/tracker/context")
    proc = start_module(ep, "--name", "tick", "--computer", "pcA", "--params",
                        json.dumps({"rate_hz": 50, "offset": 1.0}))
    try:
        assert wait_until(lambda: status.get() is not None, 15), "no status from the module"
        assert wait_until(lambda: alive_key("pcA", "tick") in seen, 5)
        st = status.get()
        assert st.module == "tick" and st.computer == "pcA" and st.pid == proc.pid
        # Its input is stale (nobody publishes a context yet): DEGRADED and listed.
        assert st.state == ModuleState.DEGRADED and "dex/tracker/context" in st.stale_inputs
        stop = threading.Event()

        def feed() -> None:
            while not stop.is_set():
                ctx_pub.put(RoadContext(stamp=1, lane_width=3.5))
                time.sleep(0.05)

        threading.Thread(target=feed, daemon=True).start()
        assert wait_until(lambda: (m := lines.get()) is not None and m.fits[0].c == 4.5, 10)
        assert wait_until(lambda: status.get().state == ModuleState.RUNNING, 5)
        assert status.get().output_rates["dex/detect/ticker/lines"] > 10
        stop.set()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
        assert wait_until(lambda: "DELETE" in seen.get(alive_key("pcA", "tick"), ""), 5)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)


@pytest.mark.parametrize(("entry", "params", "key"), [
    ("Ticker", {"context_optional": True}, "dex/tracker/context"),  # Module.input
    ("Relay", {"optional": True}, "dex/detect/ticker/lines"),  # Module.on
])
def test_a_stale_optional_input_is_listed_but_does_not_degrade(hub, entry: str, params: dict,
                                                               key: str) -> None:
    bus, ep = hub
    name = f"opt_{entry.lower()}"
    status = bus.latest(f"dex/status/{name}", timeout=5.0)
    proc = start_module(ep, "--name", name, "--params", json.dumps(params), entry=entry)
    try:
        assert wait_until(lambda: status.get() is not None, 15), "no status from the module"
        st = status.get()
        assert st.state == ModuleState.RUNNING and st.stale_inputs == [key], st
    finally:
        proc.kill()
        proc.wait(timeout=5)


def test_a_handler_input_times_out_like_a_latest_value_input(hub) -> None:
    """`Module.on`: while its topic is silent for longer than the read timeout (the registry's
    0.3 s for line reports) the input is stale, each timeout is counted, and the module is
    DEGRADED; it recovers when messages come back. A control topic (timeout 0) is never stale."""
    bus, ep = hub
    status = bus.latest("dex/status/relay", timeout=5.0)
    relayed = bus.latest("dex/detect/relay/lines", timeout=1.0)
    pub = bus.publisher("dex/detect/ticker/lines")
    key = "dex/detect/ticker/lines"
    feeding = threading.Event()
    done = threading.Event()

    def feed() -> None:
        while not done.is_set():
            if feeding.is_set():
                pub.put(LineReport(stamp=time.time_ns(), source="test", fits=[]))
            time.sleep(0.05)

    threading.Thread(target=feed, daemon=True).start()
    proc = start_module(ep, "--name", "relay", entry="Relay")
    try:
        assert wait_until(lambda: status.get() is not None, 15), "no status from the module"
        st = status.get()
        assert st.state == ModuleState.DEGRADED and st.stale_inputs == [key], st  # nothing yet
        feeding.set()
        assert wait_until(lambda: relayed.get() is not None, 10), "the handler never ran"
        assert wait_until(lambda: (s := status.get()).state == ModuleState.RUNNING and not s.stale_inputs, 5)
        before = status.get().timeouts.get(key, 0)
        feeding.clear()
        assert wait_until(lambda: (s := status.get()).state == ModuleState.DEGRADED and s.stale_inputs == [key]
                          and s.timeouts.get(key, 0) > before, 5), status.get()
        feeding.set()
        assert wait_until(lambda: (s := status.get()).state == ModuleState.RUNNING and not s.stale_inputs, 5)
    finally:
        done.set()
        proc.kill()
        proc.wait(timeout=5)


def test_bad_params_refused_before_running(hub) -> None:
    _bus, ep = hub
    proc = start_module(ep, "--params", json.dumps({"rate_hz": "fast"}))
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 2
    assert "rate_hz" in out and "Ticker" in out


def test_unknown_entry_names_what_is_missing(hub) -> None:
    _bus, ep = hub
    env = dict(os.environ, **{ENV_BUS: BusConfig(connect=[ep]).to_json()})
    out = subprocess.run([sys.executable, "-m", "topics.runtime", "tests.bus.nothing:Nope"],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and "tests.bus.nothing" in out.stderr
