"""`dexlaunch sim` edge cases as a real subprocess: bad options and outputs are refused
clearly (exit 2, the option and the value named, no traceback) before any work or file."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from dexlaunch.commands._outputs import (
    OutputError,
    check_output_file,
    prepare_output_dir,
    write_image,
)
from hal.sim.scenario import load_scenario
from hal.sim.yaml_lines import ScenarioError
from tests.cli import assert_refused, dexlaunch
from tests.conftest import DATA

RNDF = DATA / "rndf" / "swri_site_visit.rndf"


def _sim(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return dexlaunch("sim", *args, timeout=120)


_refused = assert_refused


@pytest.fixture
def scenario(tmp_path: Path) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(f"name: edge\nrndf: {RNDF}\npreset: nqe\nroute: {{lanes: ['1.1']}}\nduration: 5\nspeed: 6\n")
    return p


@pytest.mark.parametrize("value", ["-3", "nan", "0", "inf", "1e9"])
def test_run_duration_must_be_finite_positive(scenario: Path, tmp_path: Path, value: str) -> None:
    out = tmp_path / "r.json"
    _refused(_sim("run", scenario, "-o", out, "--duration", value), "--duration", repr(value))
    assert not out.exists()


def test_run_writes_and_scores_a_short_drive(scenario: Path, tmp_path: Path) -> None:
    out, plot = tmp_path / "r.json", tmp_path / "err.png"
    r = _sim("run", scenario, "-o", out, "--duration", "2", "--plot", plot)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["run"] == str(out)
    assert out.stat().st_size > 0 and plot.stat().st_size > 0


@pytest.mark.parametrize("args, needles", [
    (["-o", "/proc/r.json"], ["-o /proc/r.json", "cannot write"]),
    (["-o", "{tmp}/nodir/r.json"], ["nodir", "does not exist"]),
    (["-o", "{tmp}/r.txt"], ["-o", "r.txt", ".mcap or .json"]),
    (["-o", "{tmp}/r.json", "--plot", "{tmp}/x.xyz"], ["--plot", "x.xyz", ".xyz"]),
    (["-o", "{tmp}/r.json", "--plot", "/proc/x.png"], ["--plot /proc/x.png", "cannot write"]),
])
def test_run_refuses_bad_outputs_before_the_run(scenario: Path, tmp_path: Path, args: list[str],
                                                needles: list[str]) -> None:
    r = _sim("run", scenario, *(a.format(tmp=tmp_path) for a in args))
    _refused(r, *needles)
    assert not (tmp_path / "r.json").exists() and not (tmp_path / "r.txt").exists()


@pytest.mark.parametrize("action, out, needles", [
    ("preview", "{tmp}/p.xyz", ["-o", "p.xyz", ".xyz"]),
    ("preview", "/proc/p.png", ["-o /proc/p.png", "cannot write"]),
    ("ground", "{tmp}/g.xyz", ["-o", "g.xyz", ".xyz"]),
    ("ground", "/proc/g.png", ["-o /proc/g.png", "cannot write"]),
])
def test_images_with_bad_names_or_places_are_refused(scenario: Path, tmp_path: Path, action: str, out: str,
                                                     needles: list[str]) -> None:
    _refused(_sim(action, scenario, "-o", out.format(tmp=tmp_path)), *needles)


def test_calibrations_output_must_be_a_writable_folder(scenario: Path, tmp_path: Path) -> None:
    _refused(_sim("calibrations", scenario, "-o", "/proc/caldir"), "-o /proc/caldir", "cannot write")
    existing = tmp_path / "file.txt"
    existing.write_text("keep\n")
    _refused(_sim("calibrations", scenario, "-o", existing), str(existing), "not a folder")
    assert existing.read_text() == "keep\n"
    r = _sim("calibrations", scenario, "-o", tmp_path / "cal" / "sim")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "cal" / "sim" / "lidar_road.yaml").is_file()
    assert not [p for p in (tmp_path / "cal" / "sim").iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("value, needles", [
    ("nan", ["--at", "'nan'", "finite"]),
    ("-5", ["--at -5", "give 0 to"]),
    ("1e9", ["--at 1e+09", "give 0 to"]),
])
def test_preview_at_must_be_on_the_route(scenario: Path, tmp_path: Path, value: str, needles: list[str]) -> None:
    _refused(_sim("preview", scenario, "-o", tmp_path / "p.png", "--at", value), *needles)
    assert not (tmp_path / "p.png").exists()


def test_missing_scenario_has_no_line_zero(tmp_path: Path) -> None:
    missing = tmp_path / "nonexistent.yaml"
    r = _sim("preview", missing, "-o", tmp_path / "p.png")
    _refused(r, f"{missing}: cannot read")
    assert ":0" not in r.stderr


def test_duplicate_scenario_key_names_both_lines(tmp_path: Path) -> None:
    p = tmp_path / "dup.yaml"
    p.write_text(f"name: dup\nrndf: {RNDF}\nspeed: 5\nroute: {{lanes: ['1.1']}}\nspeed: 7\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    assert exc.value.line == 5 and "speed" in str(exc.value) and "line 3" in str(exc.value)
    p.write_text(f"name: dup\nrndf: {RNDF}\nroute: {{lanes: ['1.1']}}\ngps:\n  walk: 0.1\n  walk: 0.2\n")
    with pytest.raises(ScenarioError, match=r"dup.yaml:6: gps.walk: duplicate key .walk.; first given at line 5"):
        load_scenario(p)
    _refused(_sim("run", p, "-o", tmp_path / "r.json"), f"{p}:6: gps.walk")


def test_output_helpers(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="is a folder"):
        check_output_file(tmp_path, "-o")
    existing = tmp_path / "keep.json"
    existing.write_text("x")
    check_output_file(existing, "-o")  # an existing file is probed, not truncated
    assert existing.read_text() == "x"
    check_output_file(tmp_path / "new.json", "-o")
    assert not (tmp_path / "new.json").exists()
    with pytest.raises(OutputError, match="/proc/x.png"):
        write_image(Path("/proc/x.png"), np.zeros((4, 4, 3), np.uint8), "-o")
    with pytest.raises(OutputError, match="x.xyz"):
        write_image(tmp_path / "x.xyz", np.zeros((4, 4, 3), np.uint8), "-o")
    prepare_output_dir(tmp_path / "a" / "b", "-o")
    assert (tmp_path / "a" / "b").is_dir() and not list((tmp_path / "a" / "b").iterdir())
