"""detect_common: frame decoding, context files, the bus report, the catalog, consistency."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from modules.detect_common.catalog import DETECTORS
from modules.detect_common.context import (
    ContextFileError,
    is_straight,
    load_context,
    predicted_fits,
)
from modules.detect_common.frame import frame_to_bgr
from modules.detect_common.lines import Consistency
from modules.detect_common.result import Detection, Rejected
from modules.lanegeom import Fit
from topics.messages import CameraFrame, LineReport, PixelEncoding
from topics.messages.lines import LineKind, LinePosition


def test_yuv_frames_decode_like_opencv() -> None:
    rng = np.random.default_rng(0)
    bgr = np.repeat(rng.integers(0, 255, (48, 32, 3), dtype=np.uint8), 2, axis=1)  # equal pixel pairs
    for enc, code in ((PixelEncoding.YUYV, cv2.COLOR_BGR2YUV_YUYV), (PixelEncoding.UYVY, cv2.COLOR_BGR2YUV_UYVY)):
        data = cv2.cvtColor(bgr, code)
        frame = CameraFrame(stamp=1, camera_id="c", encoding=enc, width=64, height=48, data=data)
        assert np.abs(frame_to_bgr(frame).astype(int) - bgr).max() <= 3
    gray = CameraFrame(stamp=1, camera_id="c", encoding=PixelEncoding.MONO8, width=64, height=48,
                       data=bgr[:, :, 0].copy())
    assert frame_to_bgr(gray).shape == (48, 64, 3)


def test_context_file_and_errors(tmp_path: Path) -> None:
    ok = tmp_path / "ctx.yaml"
    ok.write_text("straight: true\nlane_width: 3.2\npredicted_lines:\n  - {a: 0, b: 0, c: 1.6, confidence: 1, "
                  "valid_length: 30}\n")
    ctx = load_context(ok)
    assert is_straight(ctx) and ctx.lane_width == 3.2 and predicted_fits(ctx)[0].c == 1.6
    assert predicted_fits(None) == [] and not is_straight(None)
    bad = tmp_path / "bad.yaml"
    bad.write_text("straight: true\nnum_lanes: 0\n")
    with pytest.raises(ContextFileError, match=r"bad.yaml:2: num_lanes"):
        load_context(bad)
    with pytest.raises(ContextFileError, match="expected a mapping"):
        (tmp_path / "list.yaml").write_text("- 1\n")
        load_context(tmp_path / "list.yaml")
    with pytest.raises(ContextFileError, match="cannot read"):
        load_context(tmp_path / "missing.yaml")


def test_detection_to_line_report() -> None:
    det = Detection(fits=[Fit(0.001, 0.01, -1.8, valid_length=30.0, start=5.0, strength=0.7,
                              position=LinePosition.LEFT, kind=LineKind.PAINT)])
    det.rejected = [Rejected("fit_mse", np.zeros((2, 2))), Rejected("fit_mse", np.zeros((2, 2)))]
    rep = det.report(stamp=42, source="rake_edge", camera="front_center")
    assert isinstance(rep, LineReport) and rep.stamp == 42 and rep.camera == "front_center"
    f = rep.fits[0]
    assert (f.c, f.confidence, f.valid_length, f.start, f.position, f.kind, f.source) == (
        -1.8, 0.7, 30.0, 5.0, LinePosition.LEFT, LineKind.PAINT, "rake_edge")
    assert det.counts() == {"fit_mse": 2}


def test_catalog_loads_every_detector_with_defaults() -> None:
    for name, entry in DETECTORS.items():
        core_cls, params_cls = entry.load()
        assert params_cls().name == name and core_cls(params_cls()) is not None


def test_consistency_rewards_agreement_with_the_last_frame() -> None:
    c = Consistency(weight=0.4, scale=0.5)
    f = Fit(0, 0, 1.8, valid_length=30, start=5, strength=1.0)
    assert c.apply([f])[0].strength == pytest.approx(0.6)  # nothing to agree with yet
    assert c.apply([f])[0].strength == pytest.approx(1.0)  # the same line again
    assert c.apply([f.shifted(2.0)])[0].strength == pytest.approx(0.6, abs=1e-3)  # jumped 2 m
