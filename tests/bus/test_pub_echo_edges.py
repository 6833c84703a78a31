"""`dexlaunch pub` and `echo` on bad input and with nobody listening: clear errors, exit 2 for
bad input, exit 1 when nothing was reached, never a traceback, never a false success."""

from __future__ import annotations

import json

import pytest

from tests.cli import dexlaunch, echo_process, finish
from tests.conftest import free_port

STATE = "{latitude: 41.5, longitude: -81.6, heading: 90}"


def refused(*args: str) -> str:
    r = dexlaunch(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "published" not in r.stderr, r.stderr
    return r.stderr


def nowhere() -> str:
    return f"tcp/127.0.0.1:{free_port()}"


def test_stamp_beyond_int64_is_refused() -> None:
    err = refused("pub", "dex/vehicle/state", "{latitude: 41.5, longitude: -81.6, heading: 90, "
                  "stamp: 99999999999999999999999}", "--connect", nowhere())
    assert "stamp" in err and "99999999999999999999999" in err


def test_stamp_bound_is_in_the_model() -> None:
    from pydantic import ValidationError

    from topics.messages import PhysicalState

    PhysicalState(stamp=2**63 - 1, latitude=0, longitude=0, heading=0)
    with pytest.raises(ValidationError):
        PhysicalState(stamp=2**63, latitude=0, longitude=0, heading=0)


def test_unknown_field_is_refused_and_named() -> None:
    err = refused("pub", "dex/vehicle/state", "{latitude: 41.5, longitude: -81.6, heading: 90, "
                  "headng: 3}", "--connect", nowhere())
    assert "headng" in err and "unknown field" in err


def test_unknown_nested_field_is_refused() -> None:
    err = refused("pub", "dex/detect/demo/lines",
                  "{fits: [{a: 0, b: 0, c: 1.5, confidence: 0.5, valid_length: 10},"
                  " {a: 0, b: 0, c: -1.5, confidence: 0.5, valid_length: 10, bogus: 1}]}",
                  "--connect", nowhere())
    assert "field fits.1.bogus: unknown field (the fields of LineFit:" in err, err
    assert "fits.0" not in err


def test_duplicate_key_is_refused_with_its_place() -> None:
    err = refused("pub", "dex/vehicle/state", "{latitude: 41.5, longitude: -81.6, heading: 90,"
                  "\n heading: 80}", "--connect", nowhere())
    assert "duplicate key 'heading'" in err and "line 2" in err


@pytest.mark.parametrize("opt", [["--count", "-1"], ["--rate", "-5"], ["--rate", "nan"],
                                 ["--rate", "inf"], ["--count", "0"]])
def test_bad_count_and_rate_are_refused(opt: list[str]) -> None:
    err = refused("pub", "dex/vehicle/state", STATE, "--connect", nowhere(), *opt)
    assert opt[0] in err


def test_invalid_port_is_refused_before_anything() -> None:
    err = refused("pub", "dex/vehicle/state", STATE, "--connect", "tcp/127.0.0.1:99999")
    assert "99999" in err
    err = refused("echo", "dex/vehicle/state", "--connect", "tcp/127.0.0.1:99999")
    assert "99999" in err


def test_pub_with_nobody_reached_exits_1_and_says_so() -> None:
    ep = nowhere()
    r = dexlaunch("pub", "dex/vehicle/state", STATE, "--connect", ep)
    assert r.returncode == 1, r.stderr
    assert "published" not in r.stderr
    assert f"no subscriber of dex/vehicle/state was reached on {ep}" in r.stderr


def test_pub_with_router_but_no_subscriber_exits_1(hub) -> None:
    _bus, ep = hub
    r = dexlaunch("pub", "dex/vehicle/state", STATE, "--connect", ep)
    assert r.returncode == 1 and "no subscriber" in r.stderr, r.stderr


def test_count_without_rate_sends_them_all(hub) -> None:
    _bus, ep = hub
    echo = echo_process(ep, "dex/vehicle/state", 3)
    try:
        # The echo must be subscribed before pub's single burst: wait until pub can see it.
        for _ in range(20):
            pub = dexlaunch("pub", "dex/vehicle/state", STATE, "--connect", ep, "--count", "3")
            if pub.returncode == 0:
                break
            assert "no subscriber" in pub.stderr, pub.stderr
        assert pub.returncode == 0, pub.stderr
        assert "published 3 PhysicalState" in pub.stderr
    finally:
        out, err = finish(echo)
    assert echo.returncode == 0, err
    assert len([json.loads(line) for line in out.splitlines()]) == 3


@pytest.mark.parametrize("opt", [["--count", "-1"], ["--timeout", "-1"], ["--timeout", "nan"],
                                 ["--timeout", "inf"]])
def test_echo_refuses_bad_count_and_timeout(opt: list[str]) -> None:
    err = refused("echo", "dex/vehicle/state", "--connect", nowhere(), *opt)
    assert opt[0] in err and opt[1] in err
