"""`dexlaunch pub`, `echo` and `topics` across real processes."""

from __future__ import annotations

import json
import subprocess
import sys

from tests.cli import dexlaunch, echo_process, finish
from tests.conftest import REPO


def test_pub_to_echo(hub) -> None:
    _bus, ep = hub
    echo = echo_process(ep, "dex/vehicle/state", 3)
    try:
        pub = dexlaunch("pub", "dex/vehicle/state", "{latitude: 41.5, longitude: -81.6, heading: 90}",
                        "--connect", ep, "--rate", "20", "--count", "60")
    finally:
        out, err = finish(echo)
    assert pub.returncode == 0, pub.stderr
    assert echo.returncode == 0, err
    msgs = [json.loads(line) for line in out.splitlines()]
    assert len(msgs) == 3
    assert msgs[0]["topic"] == "dex/vehicle/state"
    assert msgs[0]["latitude"] == 41.5 and msgs[0]["source"] == "dexlaunch-pub"


def test_pub_refuses_bad_field_and_names_it() -> None:
    r = dexlaunch("pub", "dex/vehicle/state", "{latitude: 141.5, longitude: -81.6, heading: 0}",
                  "--connect", "tcp/127.0.0.1:1")
    assert r.returncode == 2
    assert "latitude" in r.stderr and "141.5" in r.stderr


def test_echo_unknown_topic_lists_known_ones() -> None:
    r = dexlaunch("echo", "dex/nope", "--connect", "tcp/127.0.0.1:1")
    assert r.returncode == 2 and "dex/vehicle/state" in r.stderr


def test_echo_times_out_with_exit_1(hub) -> None:
    _bus, ep = hub
    r = dexlaunch("echo", "dex/route/plan", "--connect", ep, "--timeout", "0.5")
    assert r.returncode == 1 and "no message" in r.stderr


def test_topics_lists_live_topic_with_rate(hub) -> None:
    _bus, ep = hub
    pub = subprocess.Popen(
        [sys.executable, "-m", "dexlaunch", "pub", "dex/route/plan", "{lanes: ['1.1']}",
         "--connect", ep, "--rate", "20", "--count", "200"],
        cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        r = dexlaunch("topics", "--connect", ep, "--duration", "2", "--json")
    finally:
        pub.kill()
        pub.wait(timeout=5)
    rows = {row["key"]: row for row in json.loads(r.stdout)}
    assert rows["dex/route/plan"]["model"] == "RoutePlan"
    assert rows["dex/route/plan"]["rate_hz"] > 5


def test_echo_prints_enums_by_value_and_summarises_long_arrays() -> None:
    import numpy as np

    from dexlaunch.commands.echo import summarise
    from topics.messages.lines import LinePosition

    got = summarise({"fits": [{"position": LinePosition.LEFT}], "r": np.zeros(181), "f": np.ones(2)})
    assert got["fits"] == [{"position": "left"}] and got["f"] == [1.0, 1.0]
    assert got["r"].startswith("<ndarray float64 [181]")
