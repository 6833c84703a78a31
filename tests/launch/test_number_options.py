"""Every number option of the commands goes through one argparse type
(dexlaunch/commands/_args.py): NaN, infinity, a value out of range or not a number is a usage
error (exit 2) that names the option and the value, before anything starts. Before, `topics
--duration nan` was a traceback and `ps --wait inf`, `eval --vehicle-width nan`, `replay
--atol nan` and `replay --max-diffs -1` were taken as given."""

from __future__ import annotations

import argparse

import pytest

from dexlaunch.commands._args import count, non_negative, number, positive
from tests.cli import assert_refused, dexlaunch

NOWHERE = ["--connect", "tcp/127.0.0.1:9"]

CASES = [
    (["topics", *NOWHERE], "--duration", ["nan", "0", "inf"]),
    (["ps", *NOWHERE], "--wait", ["inf", "-1"]),
    (["eval", "run.mcap", "--scenario", "s.yaml"], "--vehicle-width", ["nan", "0"]),
    (["replay", "mod", "run.mcap"], "--atol", ["nan", "-1"]),
    (["replay", "mod", "run.mcap"], "--max-diffs", ["-1", "2.5"]),
    (["echo", "dex/vehicle/state", *NOWHERE], "--timeout", ["nan", "-1"]),
    (["pub", "dex/vehicle/state", "{}", *NOWHERE], "--rate", ["inf", "-5"]),
    (["camera", "grab", "images:/nowhere", "-o", "g.png"], "--timeout", ["0", "nan"]),
    (["sick-emulator", "--link", "/tmp/nowhere/lms"], "--pitch", ["inf"]),
    (["detect", "rake_edge", "f.png"], "--limit", ["-1"]),
]


@pytest.mark.parametrize(("cmd", "opt", "values"), CASES, ids=[f"{c[0]} {o}" for c, o, _ in CASES])
def test_a_bad_number_is_a_usage_error_naming_option_and_value(cmd: list[str], opt: str,
                                                              values: list[str]) -> None:
    for value in values:
        r = dexlaunch(*cmd, f"{opt}={value}", timeout=30)  # = lets "-1" through as a value
        assert_refused(r, f"argument {opt}: '{value}'")


def test_the_number_type_says_what_is_wrong() -> None:
    def says(parse, text: str) -> str:
        with pytest.raises(argparse.ArgumentTypeError) as exc:
            parse(text)
        return str(exc.value)

    assert says(positive, "0") == "'0' must be > 0"
    assert says(non_negative, "-0.5") == "'-0.5' must be >= 0"
    assert says(non_negative, "nan") == "'nan' is not a finite number"
    assert says(count, "2.5") == "'2.5' is not a whole number"
    assert says(number(1, 10, unit="m"), "11") == "'11' must be <= 10 m"
    assert says(number(), "fast") == "'fast' is not a number"
    assert positive("1e-3") == 0.001 and count("0") == 0 and number(-1, 1)("-1") == -1.0
