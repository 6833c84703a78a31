"""The evaluation on hal.sim's presets, in short: the Rake Edge on nqe and the LIDAR on nqe's
curbs find true lines within the goal (the 200-frame run is `python -m tests.detectors.simdrive`)."""

from __future__ import annotations

import numpy as np

from modules.lanegeom import Fit
from tests.detectors.simdrive import Score, camera_eval, lidar_eval, polyline_distance, to_local


def test_local_frame_and_polyline_distance() -> None:
    # Facing east (90 deg): a point 10 m east is 10 m ahead; one 2 m south is 2 m to the right.
    assert np.allclose(to_local(np.array([[10.0, 0.0], [0.0, -2.0]]), 0.0, 0.0, 90.0), [[0, 10], [2, 0]])
    line = np.array([[0.0, 0.0], [0.0, 10.0]])
    assert np.allclose(polyline_distance(np.array([[1.0, 5.0], [0.0, 12.0]]), line), [1.0, 2.0])
    s = Score()
    dense = np.column_stack([np.zeros(51), np.linspace(0.0, 50.0, 51)])
    s.add([Fit(0, 0, 0.2, valid_length=30), Fit(0, 0, 3.0, valid_length=30)], [dense])
    assert s.summary()["false_per_frame"] == 1.0 and abs(s.summary()["median_m"] - 0.2) < 1e-9


def test_rake_edge_on_nqe() -> None:
    r = camera_eval("rake_edge", "nqe", 10)
    assert r["median_m"] <= 0.10 and r["p95_m"] <= 0.25 and r["false_per_frame"] <= 0.2, r


def test_lidar_on_nqe_curbs() -> None:
    r = lidar_eval("nqe", 20)
    assert r["median_m"] <= 0.10 and r["frames_with_a_true_line"] >= 0.8, r
