"""What a detector may be handed, from the bus or a file: non-finite line fits and contexts,
absurd lane widths, scans without beams and parameters out of range are refused where they
come in (decode, `load_context`, the parameter models), so no detector runs on them.
QA found each of these running: a 1e-6 m lane took Color Roadbed 3 GB for one frame, a NaN
context emptied the detectors silently, a scan of zero beams raised in every message, and
`seed: -1` or 1e8 RANSAC hypotheses passed validation and crashed."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from modules.color_roadbed.core import ColorRoadbedParams
from modules.detect_common.context import ContextFileError, load_context
from modules.lidar_road.core import LidarRoadParams
from modules.rake_edge.core import RakeEdgeParams
from modules.side_camera.core import SideCameraParams
from modules.texture_road.core import TextureRoadParams
from tests.detectors.test_detect_cli_edges import FRAME, LANEGEOM_YAML, detect, refused
from topics import codec
from topics.messages import LidarScan, LineFit, RoadContext

LINE = {"a": 0.0, "b": 0.0, "c": 1.8, "confidence": 1.0, "valid_length": 40.0}


def decoded(model, body: dict) -> str:
    """The reason a payload of `body` is dropped as malformed (it must be)."""
    payload = codec.encode(model.model_construct(stamp=0, source="t", **body))
    with pytest.raises(codec.DecodeError) as exc:
        codec.decode(model, payload)
    return exc.value.reason


@pytest.mark.parametrize("field", ["a", "b", "c", "valid_length", "start"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_a_context_line_that_is_not_finite_is_malformed(field: str, bad: float) -> None:
    line = LineFit.model_construct(**{**LINE, field: bad})
    assert "finite" in decoded(RoadContext, {"centerline": line})
    assert "finite" in decoded(RoadContext, {"predicted_lines": [line]})


@pytest.mark.parametrize(("body", "words"), [
    ({"lane_width": 1e-6}, "greater than or equal to 1"), ({"lane_width": 50.0}, "less than"),
    ({"lane_width": float("inf")}, "finite"), ({"num_lanes": 1_000_000}, "less than")])
def test_a_context_that_is_no_road_is_malformed(body: dict, words: str) -> None:
    assert words in decoded(RoadContext, body)
    RoadContext(stamp=0, lane_width=3.6, num_lanes=3)  # a road is fine


def test_a_context_file_with_a_tiny_lane_is_refused_at_its_line(tmp_path) -> None:
    f = tmp_path / "micro.yaml"
    f.write_text("straight: true\nlane_width: 1.0e-6\n")
    with pytest.raises(ContextFileError, match=r"micro.yaml:2: lane_width: Input should be"):
        load_context(f)


def test_a_scan_without_beams_is_malformed() -> None:
    empty = {"ranges": np.zeros(0, np.float32), "flags": np.zeros(0, np.uint16),
             "reflectivity": np.zeros(0, np.uint8)}
    assert "no beams" in decoded(LidarScan, empty)


@pytest.mark.parametrize("params", [RakeEdgeParams, ColorRoadbedParams, LidarRoadParams,
                                    SideCameraParams, TextureRoadParams])
def test_a_negative_seed_is_refused(params) -> None:
    with pytest.raises(ValidationError, match="greater than or equal to 0"):
        params.model_validate({"seed": -1})


def test_parameters_must_be_finite_and_ransac_bounded() -> None:
    with pytest.raises(ValidationError, match="finite"):
        RakeEdgeParams.model_validate({"ransac": {"cutoff_far": float("inf")}})
    with pytest.raises(ValidationError, match="less than or equal to 10000"):
        RakeEdgeParams.model_validate({"ransac": {"hypotheses": 100_000_000}})


def test_the_command_refuses_such_parameters_naming_the_field() -> None:
    refused(detect("rake_edge", FRAME, "--calibration", LANEGEOM_YAML, "--params",
                   '{"ransac": {"cutoff_far": Infinity, "cutoff_near": Infinity}}'),
            "--params: ransac.cutoff_near: Input should be a finite number")
