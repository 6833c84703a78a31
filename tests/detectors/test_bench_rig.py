"""bench/detectors.py times the rig DEXTER's manifest runs: one core per camera detector there."""

from __future__ import annotations

import importlib.util
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def load_bench():
    spec = importlib.util.spec_from_file_location("bench_detectors", REPO / "bench" / "detectors.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_rig_is_the_manifests_camera_detectors() -> None:
    bench = load_bench()
    rig = bench.manifest_rig(REPO / "manifests" / "dexter.yaml")
    placed = {(name, camera) for name, camera, _ in rig}
    assert placed == {
        ("edge_crawler", "front_center"), ("rake_edge", "front_left"), ("color_roadbed", "front_left"),
        ("texture_road", "front_left"), ("rake_edge_ipd", "front_right"),
        ("side_camera_left", "side_left"), ("side_camera_right", "side_right"),
    }  # the IR camera's Color Roadbed is not one of the five lane cameras
    cores = {name: detect.__self__ for name, _, detect in rig}
    # Built by the node's own rule: the side follows the camera.
    assert cores["side_camera_left"].p.side == "left"
    assert cores["side_camera_right"].p.side == "right"
