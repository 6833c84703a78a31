"""`python -m topics.runtime` on user errors: one line and exit 2, no traceback. Each of these
was a traceback (exit 1): a bad --log-level, a --name Zenoh refuses as a key chunk, a $DEX_BUS
that is not JSON, has unknown keys or a bad mode; and JSON Infinity in the demo's --params was
accepted, then failed in setup."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tests.conftest import REPO


def runtime(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "topics.runtime", "dexlaunch.demo:DemoVehicle",
                           *args], cwd=REPO, capture_output=True, text=True, timeout=60,
                          env={**os.environ, **(env or {})})


@pytest.mark.parametrize(("args", "env", "words"), [
    (["--log-level", "bogus"], None, "--log-level"),
    (["--name", "a/b?c"], None, "--name 'a/b?c'"),
    ([], {"DEX_BUS": "{not json"}, "$DEX_BUS"),
    ([], {"DEX_BUS": '{"foo": 1}'}, "$DEX_BUS"),
    ([], {"DEX_BUS": '{"mode": "weird"}'}, "bus mode must be peer, router or client"),
    (["--params", '{"rate_hz": Infinity}'], None, "finite number"),
], ids=["log-level", "name", "bus-not-json", "bus-unknown-key", "bus-mode", "params-infinity"])
def test_user_errors_are_one_line_and_exit_2(args: list[str], env: dict[str, str] | None,
                                              words: str) -> None:
    r = runtime(*args, env=env)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr and words in r.stderr, r.stderr
