"""Scenario files: every shipped scenario loads and builds; bad values name file and line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hal.sim.scenario import load_scenario
from hal.sim.world import World
from hal.sim.yaml_lines import ScenarioError
from tests.conftest import REPO

SCENARIOS = sorted((REPO / "scenarios").glob("*.yaml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_build(path: Path, shared_data: Path) -> None:
    world = World(load_scenario(path))
    assert world.route.curve.length > 50.0
    assert world.scenario.preset == path.stem


def test_bad_value_names_file_line_and_value(tmp_path: Path) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text("name: x\nrndf: a.rndf\npreset: plumbrook\nlighting:\n  sun_elevation: -5\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    assert exc.value.line == 5
    assert str(p) in str(exc.value) and "-5" in str(exc.value)


def test_unknown_preset_and_key(tmp_path: Path) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text("name: x\nrndf: a.rndf\npreset: moon\n")
    with pytest.raises(ScenarioError, match=r"bad.yaml:3: .*unknown preset 'moon'"):
        load_scenario(p)
    p.write_text("name: x\nrndf: a.rndf\nsped: 3\n")
    with pytest.raises(ScenarioError, match=r"bad.yaml:3: sped"):
        load_scenario(p)


def test_cli_reports_bad_scenario_without_traceback(tmp_path: Path) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text("name: x\nrndf: missing.rndf\n")
    r = subprocess.run([sys.executable, "-m", "dexlaunch", "sim", "run", str(p), "-o", str(tmp_path / "r.json")],
                       capture_output=True, text=True, timeout=60, cwd=REPO)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and "missing.rndf" in r.stderr


def test_mdf_route_visits_the_checkpoints_in_order(shared_data: Path) -> None:
    from hal.sim.scenario import scenario_from_dict
    from modules.roadnet import load_mdf

    rndf, mdf = shared_data / "rndf" / "swri_site_visit.rndf", shared_data / "rndf" / "swri_site_visit.mdf"
    # At the RNDF's own lane width the rebuilt second lanes stay on their waypoints.
    world = World(scenario_from_dict({"rndf": str(rndf), "route": {"mdf": str(mdf)}, "lane_width": 4.572}))
    where = {c.number: c.waypoint for lane in world.graph.rndf.lanes for c in lane.checkpoints}
    pts = np.array([world.graph.points_en[where[n]] for n in load_mdf(mdf).checkpoints])
    proj = [world.route.curve.project(p) for p in pts]  # nearest: the adjacent lane is 4 m away
    s, lateral = np.array([p.s for p in proj]), np.array([p.lateral for p in proj])
    assert np.all(np.diff(s) > 0), f"checkpoints out of order along the route: {s}"
    assert np.abs(lateral).max() < 1.0
    assert [str(p.lane) for p in world.pieces] == ["1.2", "2.1", "2.2", "1.1"]
