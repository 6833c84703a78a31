"""The map-following baseline (issue 8 acceptance; thesis 10.4, Figure 28): on Plum Brook's
scenario the car that follows the raw a priori map with the scenario's GPS error leaves its
lane, while the same car on the true road, same GPS, mostly stays in."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from hal.sim.evaluate import score_poses
from hal.sim.runner import run_lockstep
from hal.sim.scenario import load_scenario
from hal.sim.world import World
from tests.conftest import REPO

PLUMBROOK = REPO / "scenarios" / "plumbrook.yaml"


def test_following_the_map_leaves_the_lane(shared_data: Path) -> None:
    world = World(load_scenario(PLUMBROOK))
    on_map = score_poses(world, run_lockstep(world, "map").poses)
    on_road = score_poses(world, run_lockstep(world, "truth").poses)
    assert on_map.distance_m > 300  # it drove the route
    assert on_map.first_exit_s is not None and on_map.first_exit_s < 20.0
    assert on_map.fraction_in_lane < 0.6
    assert on_map.max_abs_error_m > 1.0  # more than half a 3 m lane: on the other lane or the verge
    assert on_road.fraction_in_lane > on_map.fraction_in_lane + 0.15
    assert on_road.mean_abs_error_m < 0.6 * on_map.mean_abs_error_m


def test_runs_are_deterministic(shared_data: Path) -> None:
    world = World(load_scenario(PLUMBROOK))
    a = run_lockstep(world, "map", duration=10.0).poses
    b = run_lockstep(world, "map", duration=10.0).poses
    assert [p.model_dump() for p in a] == [p.model_dump() for p in b]


def test_sim_run_then_eval(tmp_path: Path, shared_data: Path) -> None:
    run = tmp_path / "run.mcap"
    r = subprocess.run([sys.executable, "-m", "dexlaunch", "sim", "run", str(PLUMBROOK), "--follow", "map",
                        "-o", str(run), "--duration", "40"], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert r.returncode == 0, r.stderr
    e = subprocess.run([sys.executable, "-m", "dexlaunch", "eval", str(run), "--scenario", str(PLUMBROOK)],
                       capture_output=True, text=True, timeout=120, cwd=REPO)
    assert e.returncode == 0, e.stderr
    card = json.loads(e.stdout)
    assert card["samples"] == 401 and card["fraction_in_lane"] < 0.8
    assert card["fraction_in_lane"] == json.loads(r.stdout)["fraction_in_lane"]
