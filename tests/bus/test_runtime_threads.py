"""Zenoh's runtime in a module process: two threads (rx, and app for the rest) unless
ZENOH_RUNTIME says otherwise (topics/bus/config.py RUNTIME)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from tests.conftest import REPO, wait_until
from topics.bus import ENV_BUS, BusConfig
from topics.bus.config import ENV_ZENOH_RUNTIME
from topics.runtime import alive_key


def thread_names(pid: int) -> list[str]:
    names = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            names.append(Path(f"/proc/{pid}/task/{tid}/comm").read_text().strip())
        except OSError:
            pass  # the thread ended meanwhile
    return names


def zenoh_threads_of_module(hub, name: str, runtime: str | None, want: str) -> list[str]:
    """Zenoh's thread names in a module process, once its link is up and `want` is among them."""
    bus, ep = hub
    seen: set[str] = set()
    sub = bus.session.liveliness().declare_subscriber(
        alive_key("", name), lambda s: seen.add(str(s.kind)), history=True)
    env = {k: v for k, v in os.environ.items() if k != ENV_ZENOH_RUNTIME}
    env[ENV_BUS] = BusConfig(connect=[ep]).to_json()
    if runtime is not None:
        env[ENV_ZENOH_RUNTIME] = runtime
    proc = subprocess.Popen(
        [sys.executable, "-m", "topics.runtime", "tests.bus.sample_modules:Ticker", "--name", name],
        cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        # Its token reached the hub, so it has a link and the link's tasks are running.
        assert wait_until(lambda: any("PUT" in k for k in seen), 15), "module never came up"

        def zenoh_threads() -> list[str]:
            return [n for n in thread_names(proc.pid) if n.split("-")[0] in ("app", "acc", "tx", "rx", "net")]

        wait_until(lambda: want in zenoh_threads(), 5)
        return zenoh_threads()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        sub.undeclare()


def test_module_runs_zenoh_on_rx_and_one_worker_by_default(hub) -> None:
    names = zenoh_threads_of_module(hub, "onew", None, "rx-0")
    # app-1.. are tokio's blocking-pool threads (block_in_place), named like its workers.
    assert "app-0" in names and "rx-0" in names, names
    assert all(n.startswith(("app-", "rx-")) for n in names), names  # tx, acc, net on app


def test_a_given_zenoh_runtime_is_kept(hub) -> None:
    names = zenoh_threads_of_module(hub, "ownrt", "(app: (worker_threads: 1), rx: (worker_threads: 1))", "tx-0")
    assert "rx-0" in names and "tx-0" in names, names

