"""The launcher runs each module's Zenoh on two threads (rx, and app for the rest) unless the
module's `env` says otherwise; forked modules read `ZENOH_RUNTIME` when their session opens, after the fork."""

from __future__ import annotations

import os
from pathlib import Path

from tests.conftest import free_port
from tests.launch.helpers import LauncherProc, wait_until, write_manifest

ZENOH_DEFAULT = "(app: (worker_threads: 1))"  # names only what Zenoh defaults to anyway


def zenoh_threads(pid: int) -> set[str]:
    """The names of a process's Zenoh worker threads, without their numbers (rx-0 -> rx)."""
    names = set()
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            comm = Path(f"/proc/{pid}/task/{task}/comm").read_text().strip()
        except OSError:
            continue
        head = comm.rsplit("-", 1)[0]
        if head in {"app", "acc", "tx", "rx", "net"}:
            names.add(head)
    return names


def test_our_runtime_unless_a_module_sets_its_own(tmp_path: Path) -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    man = write_manifest(tmp_path / "rt.yaml", "rt", [{"name": "pc", "listen": [ep]}], [
        {"name": "one", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc"},
        {"name": "own", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc",
         "env": {"ZENOH_RUNTIME": ZENOH_DEFAULT}}])
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line("pc/one: running", 20) and la.wait_line("pc/own: running", 20), \
            la.text()
        one, own = la.started()["one"][0], la.started()["own"][0]
        # Both forked by the zygote (a fresh interpreter would prove nothing about the fork).
        assert b"dexlaunch" in Path(f"/proc/{own}/cmdline").read_bytes()
        assert wait_until(lambda: "tx" in zenoh_threads(own), 10), zenoh_threads(own)
        assert zenoh_threads(one) <= {"app", "rx"}, zenoh_threads(one)
        assert la.stop() == 0
    finally:
        la.close()
