"""`dexlaunch ps` and `echo` on hostile wire data: NaN and infinite numbers, control characters
in text, and topic keys Zenoh refuses. Tables stay readable, `--json` stays valid JSON, no
tracebacks."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest

from tests.cli import assert_refused, dexlaunch, echo_process, finish
from tests.conftest import REPO, free_port
from topics.bus import Bus
from topics.messages import LidarScan, ModuleStatus

EVIL = "x\u001b[2J\nrow"


@contextmanager
def publishing(bus: Bus, key: str, msg, period: float = 0.1) -> Iterator[None]:
    """Put `msg` on `key` every `period` s until the block ends."""
    pub = bus.publisher(key, type(msg))
    stop = threading.Event()

    def loop() -> None:
        while not stop.is_set():
            pub.put(msg)
            stop.wait(period)

    t = threading.Thread(target=loop, daemon=True)
    t.start()
    try:
        yield
    finally:
        stop.set()
        t.join(timeout=5)


def evil_status() -> ModuleStatus:
    return ModuleStatus(stamp=1, module=EVIL, pid=5, uptime=math.nan, cpu_percent=math.inf,
                        stale_inputs=["dex/a\x07b"], message="bad\r\nthing\x1b[31m",
                        output_rates={"dex/status/fake": math.nan})


def ps(ep: str, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "ps", "--connect", ep,
                           "--wait", "1.5", *extra], cwd=REPO, capture_output=True, text=True,
                          timeout=60)


# 1. the table --------------------------------------------------------------------------------

def test_table_cells_show_non_finite_numbers_as_dash_and_escape_text() -> None:
    from dexlaunch.status_table import Row, render

    row = Row("pc\n1", EVIL, "running", pid=5, uptime_s=math.nan, cpu_percent=math.inf,
              rates={"dex/x\x1b": (math.nan, 10.0)}, stale_inputs=["dex/a\x07b"],
              message="m\x1b[2J")
    lines = render([row])
    assert len(lines) == 2
    body = lines[1]
    assert not any(ord(c) < 32 or ord(c) == 127 for c in body), repr(body)
    assert "x\\x1b[2J\\nrow" in body and "pc\\n1" in body and "a\\x07b" in body
    assert "m\\x1b[2J" in body and "x\\x1b -" in body
    assert "nan" not in body and "inf" not in body
    cols = body.split()
    assert cols[4] == "-"  # uptime


def test_ps_table_with_nan_status_has_no_traceback(hub) -> None:
    bus, ep = hub
    with publishing(bus, "dex/status/fake", evil_status()):
        r = ps(ep)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    assert "x\\x1b[2J\\nrow" in r.stdout, r.stdout
    assert "\x1b" not in r.stdout and "\r" not in r.stdout
    row = [ln for ln in r.stdout.splitlines() if "x\\x1b" in ln]
    assert len(row) == 1 and "nan" not in row[0] and "inf" not in row[0], r.stdout


# 2. --json -----------------------------------------------------------------------------------

def test_jsonsafe_turns_non_finite_into_null() -> None:
    from dexlaunch.jsonsafe import dumps

    text = dumps({"a": math.nan, "b": [math.inf, -math.inf, 1.0],
                  "c": np.array([np.nan, 2.0], dtype=np.float32), "d": np.float64(np.inf),
                  "e": (1, math.nan), "f": np.int64(3), "g": "ok"})
    assert json.loads(text) == {"a": None, "b": [None, None, 1.0], "c": [None, 2.0],
                                "d": None, "e": [1, None], "f": 3, "g": "ok"}


def test_ps_json_with_nan_status_is_valid_json(hub) -> None:
    bus, ep = hub
    with publishing(bus, "dex/status/fake", evil_status()):
        r = ps(ep, "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout, parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    mods = [m for m in out["modules"] if m["module"] == EVIL]
    assert len(mods) == 1, out
    assert mods[0]["uptime_s"] is None and mods[0]["cpu_percent"] is None


def test_echo_json_with_nan_ranges_is_valid_json(hub) -> None:
    bus, ep = hub
    scan = LidarScan(stamp=1, ranges=np.array([np.nan, np.inf, 1.0], dtype=np.float32),
                     flags=np.zeros(3, dtype=np.uint16), reflectivity=np.zeros(3, dtype=np.uint8))
    proc = echo_process(ep, "dex/lidar/a/scan", 2, timeout_s=20)
    try:
        with publishing(bus, "dex/lidar/a/scan", scan):
            out, err = finish(proc, timeout=40)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
    assert proc.returncode == 0, err
    lines = out.splitlines()
    assert len(lines) == 2, out
    for line in lines:
        msg = json.loads(line, parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
        assert msg["ranges"] == [None, None, 1.0]


# 3. keys Zenoh refuses -----------------------------------------------------------------------

@pytest.mark.parametrize("key", ["dex/status/a?b", "dex/status/#", "dex/status/$*",
                                 "dex/status/a$b", "dex//status", "dex/status/"])
def test_registry_refuses_keys_zenoh_rejects(key: str) -> None:
    from topics import registry

    with pytest.raises(registry.UnknownTopic) as exc:
        registry.lookup(key)
    assert repr(key) in str(exc.value)
    assert "known topics" not in str(exc.value)  # the reason, not the list


def test_registry_still_resolves_good_keys() -> None:
    from topics import registry

    assert registry.lookup("dex/status/a").key == "dex/status/*"
    assert registry.lookup("dex/detect/*/lines").key == "dex/detect/*/lines"
    with pytest.raises(registry.UnknownTopic, match="known topics"):
        registry.lookup("dex/nope")


@pytest.mark.parametrize("key", ["dex/status/a?b", "dex/status/#", "dex/status/$*"])
def test_echo_and_pub_refuse_bad_keys(key: str) -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    assert_refused(dexlaunch("echo", key, "--timeout", "1", "--connect", ep, timeout=30),
                   "error:", repr(key))
    assert_refused(dexlaunch("pub", key, "{module: fake}", "--connect", ep, timeout=30),
                   "error:", repr(key))

