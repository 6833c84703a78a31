"""Shared test fixtures: paths to the real data in ../shared, and free loopback ports."""

from __future__ import annotations

import signal
import socket
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from topics.bus import Bus, BusConfig

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
DATA = SHARED / "data"


def free_port() -> int:
    """A TCP port that was free on 127.0.0.1 a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(pred: Callable[[], Any], timeout: float, step: float = 0.02) -> Any:
    """Poll `pred` until it is truthy or `timeout` s pass; returns its last value."""
    deadline = time.monotonic() + timeout
    while True:
        got = pred()
        if got or time.monotonic() > deadline:
            return got
        time.sleep(step)


def stop_process(proc: subprocess.Popen[Any], sig: int = signal.SIGTERM, timeout: float = 10) -> None:
    """Stop a process a test started: `sig`, then SIGKILL if it has not ended in `timeout` s."""
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


def start_thread(run: Callable[[threading.Event], Any]) -> tuple[threading.Thread, threading.Event]:
    """`run(stop)` (a Player's, a CameraPump's) on a daemon thread: (thread, stop event)."""
    stop = threading.Event()
    th = threading.Thread(target=run, args=(stop,), daemon=True)
    th.start()
    return th, stop


@pytest.fixture
def shared_data() -> Path:
    if not DATA.is_dir():
        pytest.fail(f"shared data not found at {DATA}: tests read ../shared/data beside the repo")
    return DATA


@pytest.fixture
def hub() -> Iterator[tuple[Bus, str]]:
    """A router-mode bus session on a free loopback port, as a launcher holds one.

    Module processes and peers connect to its endpoint. Like the launcher's router, it routes
    data between peers until they have linked to each other directly, so no message is lost to
    the moment two peers take to find each other.
    """
    ep = f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(mode="router", listen=[ep]))
    yield bus, ep
    bus.close()
