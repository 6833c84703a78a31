"""The live session's detector scoring (hal.sim.detector_score.LiveScores) and the simulated
rig's calibration files that the detector nodes of manifests/sim_detectors.yaml read."""

from __future__ import annotations

import numpy as np
import pytest

from hal.sim.detector_score import LiveScores, scores_text, to_local
from hal.sim.rig import rig_calibrations
from hal.sim.scenario import load_scenario
from hal.sim.world import World
from modules.lanegeom.calibration_io import dump_calibration
from tests.conftest import REPO
from topics.messages import LineFit, LineReport

PLUMBROOK = REPO / "scenarios" / "plumbrook.yaml"


def test_calibration_files_are_the_simulated_rigs() -> None:
    cals = rig_calibrations(load_scenario(PLUMBROOK))
    folder = REPO / "manifests" / "calib" / "sim"
    assert sorted(p.stem for p in folder.glob("*.yaml")) == sorted(cals)
    for stem, cal in cals.items():
        assert (folder / f"{stem}.yaml").read_text() == dump_calibration(cal), (
            f"{stem}.yaml is stale: run dexlaunch sim calibrations scenarios/plumbrook.yaml -o manifests/calib/sim")


def _report(fits: list[tuple[float, float, float]], source: str = "rake_edge", camera: str = "front_left") -> LineReport:
    return LineReport(stamp=1, source=source, camera=camera, fits=[
        LineFit(a=a, b=b, c=c, confidence=0.8, valid_length=25.0, start=3.0) for a, b, c in fits])


def test_live_scores_find_a_true_line_and_count_a_false_one(shared_data) -> None:
    world = World(load_scenario(PLUMBROOK))
    lane = next(iter(world.lanes.values()))
    right = lane.edges()[1]
    k = len(right) // 3
    d = right[k + 1] - right[k]
    heading = float(np.degrees(np.arctan2(d[0], d[1])))  # compass: 0 north, clockwise
    east, north = right[k] - 1.8 * np.array([np.cos(np.radians(heading)), -np.sin(np.radians(heading))])
    local = to_local(right, east, north, heading)
    near = local[(local[:, 1] > 4) & (local[:, 1] < 21) & (np.abs(local[:, 0]) < 5)]  # not the loop's far side
    a, b, c = np.polyfit(near[:, 1], near[:, 0], 2)
    scores = LiveScores(world, None, [])
    scores.add(_report([(a, b, c), (a, b, c + 2.0)]), float(east), float(north), heading)
    scores.add(_report([(a, b, c + 0.1)], camera="front_right"), float(east), float(north), heading)
    s = scores.summary()
    assert set(s) == {"rake_edge@front_left", "rake_edge@front_right"}
    left = s["rake_edge@front_left"]
    assert left["median_m"] < 0.03 and left["false_per_frame"] == 1.0 and left["frames_with_a_true_line"] == 1.0
    assert s["rake_edge@front_right"]["median_m"] == pytest.approx(0.1, abs=0.03)
    assert "rake_edge@front_left: 1 reports; true lines in 100 %" in scores_text(s)[0]
    with pytest.raises(ValueError, match="ground raster"):
        scores.add(_report([], source="texture_road"), float(east), float(north), heading)
