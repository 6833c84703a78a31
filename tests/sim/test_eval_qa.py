"""`dexlaunch eval` refuses what it cannot score truly, as a real subprocess (QA's findings):
an output that is one of its inputs, a run from another route, non-finite or no poses, outputs
that cannot be written, a missing scenario. Exit 2 (1 for a failed write), no traceback, and
nothing scored or written before the refusal."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from hal.sim.poselog import write_mcap
from tests.cli import assert_refused, dexlaunch
from tests.conftest import DATA, REPO
from topics.messages import TruePose


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(scenario, run): a copy of Plum Brook's scenario (so no test can harm the repo's) and a
    3 s run of it made once by `dexlaunch sim run`."""
    if not DATA.is_dir():
        pytest.fail(f"shared data not found at {DATA}")
    d = tmp_path_factory.mktemp("eval_qa")
    scen = d / "plumbrook.yaml"
    text = (REPO / "scenarios" / "plumbrook.yaml").read_text()
    scen.write_text(re.sub(r"(?m)^rndf: .*$", f"rndf: {DATA / 'rndf' / 'swri_site_visit.rndf'}", text))
    run = d / "run.json"
    r = dexlaunch("sim", "run", scen, "-o", run, "--duration", "3", timeout=120)
    assert r.returncode == 0, r.stderr
    return scen, run


@pytest.fixture
def scen(made: tuple[Path, Path]) -> Path:
    return made[0]


@pytest.fixture
def run(made: tuple[Path, Path], tmp_path: Path) -> Path:
    """The run copied into this test's folder, where its default outputs go."""
    return Path(shutil.copy(made[1], tmp_path / "run.json"))


def _eval(log: Path, scen: Path, *args: str | Path) -> subprocess.CompletedProcess[str]:
    return dexlaunch("eval", log, "--scenario", scen, *args, timeout=60)


def _poses(run: Path) -> list[dict]:
    return json.loads(run.read_text())


def _nothing_written(log: Path) -> bool:
    return not log.with_suffix(".eval.json").exists() and not log.with_suffix(".eval.png").exists()


def test_an_output_that_is_an_input_is_refused(run: Path, scen: Path, tmp_path: Path) -> None:
    before, scen_before = run.read_bytes(), scen.read_bytes()
    link = tmp_path / "link.json"
    link.symlink_to(run)
    for option, path in [("--json", run), ("--json", link), ("--json", tmp_path / "." / ".." / tmp_path.name / "run.json"),
                         ("--json", scen)]:
        r = _eval(run, scen, option, path)
        assert_refused(r, f"{option} {path}", "is an input")
        assert r.stdout == ""
    r = _eval(run, scen, "--json", tmp_path / "o.png", "--plot", tmp_path / "o.png")
    assert_refused(r, "--plot", "--json", "the same file")
    assert run.read_bytes() == before and scen.read_bytes() == scen_before
    assert _nothing_written(run) and not (tmp_path / "o.png").exists()


def test_a_run_from_another_route_is_refused(run: Path, scen: Path, tmp_path: Path) -> None:
    poses = _poses(run)
    far = tmp_path / "far.json"  # 0.01 deg north: 1.1 km away, a run of another course
    far.write_text(json.dumps([{**p, "latitude": p["latitude"] + 0.01} for p in poses]))
    r = _eval(far, scen)
    assert_refused(r, str(far), "does not belong to", "route")
    assert re.search(r"1\d\d\d m", r.stderr), r.stderr  # says by how far
    assert r.stdout == "" and _nothing_written(far)
    near = tmp_path / "near.json"  # 5 m off: a bad drive of this route, scored as one
    near.write_text(json.dumps([{**p, "latitude": p["latitude"] + 5 / 111_000} for p in poses]))
    r = _eval(near, scen)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["mean_abs_error_m"] > 2.0


@pytest.mark.parametrize("kind, field, value", [
    ("json", "latitude", math.nan), ("json", "longitude", math.inf), ("mcap", "latitude", math.nan)])
def test_non_finite_poses_are_refused_when_read(run: Path, scen: Path, tmp_path: Path, kind: str,
                                                field: str, value: float) -> None:
    poses = _poses(run)
    poses[5][field] = value
    if kind == "json":
        log = tmp_path / "bad.json"
        log.write_text(json.dumps(poses))  # NaN / Infinity, as Python's json writes them
    else:
        log = tmp_path / "bad.mcap"
        write_mcap(log, {"dex/truth/pose": [TruePose.model_validate(p) for p in poses]})
    r = _eval(log, scen)
    assert_refused(r, str(log), "pose 5", field, "not a finite number")
    assert r.stdout == "" and _nothing_written(log)


@pytest.mark.parametrize("text, needle", [("[]", "no poses"), ("{}", "not a JSON list")])
def test_a_run_with_no_poses_is_refused(scen: Path, tmp_path: Path, text: str, needle: str) -> None:
    log = tmp_path / "empty.json"
    log.write_text(text)
    assert_refused(_eval(log, scen), str(log), needle)
    assert _nothing_written(log)


@pytest.mark.parametrize("args, needles", [
    (["--plot", "{tmp}/x.xyz"], ["--plot", "x.xyz", ".xyz"]),
    (["--plot", "{tmp}/nodir/x.png"], ["--plot", "nodir", "does not exist"]),
    (["--plot", "/proc/x.png"], ["--plot /proc/x.png", "cannot write"]),
    (["--json", "{tmp}/nodir/x.json"], ["--json", "nodir", "does not exist"]),
    (["--json", "{tmp}"], ["--json", "is a folder"]),
    (["--json", "/proc/x.json"], ["--json /proc/x.json", "cannot write"]),
])
def test_bad_outputs_are_refused_before_scoring(run: Path, scen: Path, tmp_path: Path, args: list[str],
                                                needles: list[str]) -> None:
    r = _eval(run, scen, *(a.format(tmp=tmp_path) for a in args))
    assert_refused(r, *needles)
    assert r.stdout == "" and _nothing_written(run)
    assert not (tmp_path / "nodir").exists()


@pytest.mark.parametrize("option", ["--plot", "--json"])
def test_a_failed_write_is_an_error(run: Path, scen: Path, tmp_path: Path, option: str) -> None:
    """/dev/full takes the open of the output check and fails the write itself."""
    if not os.path.exists("/dev/full"):
        pytest.fail("this test needs /dev/full")
    full = tmp_path / ("full.png" if option == "--plot" else "full.json")
    full.symlink_to("/dev/full")
    r = _eval(run, scen, option, full)
    assert_refused(r, f"{option} {full}", "cannot write", code=1)
    assert r.stdout == ""  # no scorecard naming an output that is not there


def test_missing_scenario_has_no_line_zero(run: Path, tmp_path: Path) -> None:
    for scen in (tmp_path / "nope.yaml", tmp_path):
        r = _eval(run, scen)
        assert_refused(r, f"{scen}: cannot read")
        assert ":0" not in r.stderr
