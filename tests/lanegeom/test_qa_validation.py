"""Inputs QA found unchecked: calibration values that crash or mislead later, pose changes and
fits that are not finite or absurdly large, RANSAC arrays of different lengths."""

import tracemalloc

import numpy as np
import pytest

from modules.lanegeom.calibration_io import CalibrationError, parse_calibration
from modules.lanegeom.fit import Fit
from modules.lanegeom.merge import merge_fits
from modules.lanegeom.pose import PoseChange, apply_to_fit
from modules.lanegeom.ransac import ransac_fit

HEAD = "calibration_id: c\nkind: camera\nimage_size: [640, 480]\n"
UDACITY_H = [
    [0.0008531503622422134, 7.141011700151682e-07, -0.5451211317232436],
    [-2.827678671874116e-05, 2.1545435057239503e-05, 1.0],
    [1.6508129430306055e-22, 0.0006807082231407826, -0.2850234104624297],
]


def _refused(text: str) -> str:
    with pytest.raises(CalibrationError) as err:
        parse_calibration(text, "c.yaml")
    return str(err.value)


# --- image_size -------------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("size", "shown"),
    [
        ("[0.5, 0.5]", "[0.5, 0.5]"),
        ("[1280.9, 720.9]", "[1280.9, 720.9]"),
        ("[1280, true]", "[1280, True]"),
        ("[1e12, 1e12]", "[1000000000000.0, 1000000000000.0]"),
        ("[0, 480]", "[0.0, 480.0]"),
        ("[100001, 480]", "[100001.0, 480.0]"),
        ("[-640, 480]", "[-640.0, 480.0]"),
    ],
)
def test_image_size_must_be_two_whole_numbers_from_1_to_100000(size: str, shown: str) -> None:
    message = _refused(f"calibration_id: c\nkind: camera\nimage_size: {size}\n")
    assert message.startswith("c.yaml:3: image_size") and shown in message


def test_whole_image_sizes_at_the_limits_load() -> None:
    assert parse_calibration("calibration_id: c\nimage_size: [1, 100000]\n", "c.yaml").size == (1, 100000)
    assert parse_calibration("calibration_id: c\nimage_size: [640.0, 480.0]\n", "c.yaml").size == (640, 480)


# --- ground_from_image, distortion, mount, residuals -------------------------------------------

@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("scale", [1e-110, 1.0, 1e300])
def test_a_scaled_homography_is_not_singular_and_maps_the_same(scale: float) -> None:
    h = (np.array(UDACITY_H) * scale).tolist()
    cal = parse_calibration(HEAD + f"ground_from_image: {h}\n", "c.yaml")
    ref = parse_calibration(HEAD + f"ground_from_image: {UDACITY_H}\n", "c.yaml")
    px = np.array([[640.0, 700.0], [300.0, 500.0]])
    assert np.allclose(cal.image_to_ground(px), ref.image_to_ground(px), rtol=1e-12)
    assert np.allclose(cal.ground_to_image(np.array([[0.0, 10.0]])), ref.ground_to_image(np.array([[0.0, 10.0]])))


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("scale", [1e-110, 1.0, 1e300])
def test_a_singular_homography_is_refused_at_any_scale(scale: float) -> None:
    h = (np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]]) * scale).tolist()
    assert _refused(HEAD + f"ground_from_image: {h}\n").startswith("c.yaml:4: ground_from_image is singular")


@pytest.mark.parametrize(
    ("dist", "shown"),
    [
        ("[1e200, 0, 0, 0]", "1e+200"),
        ("[0, -2e6, 0, 0, 0]", "-2000000.0"),
        ("[[0, 0], [0, 0]]", "[[0, 0], [0, 0]]"),
        ("[0, 0, 0, .inf]", "inf"),
    ],
)
def test_distortion_must_be_a_flat_list_of_sensible_numbers(dist: str, shown: str) -> None:
    message = _refused(HEAD + f"distortion: {dist}\n")
    assert message.startswith("c.yaml:4: distortion") and shown in message


def test_large_but_sane_distortion_loads() -> None:
    cal = parse_calibration(HEAD + "distortion: [-0.27, 0.08, 0, 0, 1e6]\n", "c.yaml")
    assert cal.distortion.tolist() == [-0.27, 0.08, 0.0, 0.0, 1e6]


@pytest.mark.parametrize(
    ("text", "start", "shown"),
    [
        (HEAD + "mount: {x: 0, y: .nan, z: 1.5}\n", "c.yaml:4: mount", "nan"),
        (HEAD + "mount:\n  pitch: -.inf\n", "c.yaml:5: mount: pitch", "-inf"),  # the block's line
        ("calibration_id: l\nkind: lidar\nmount: {y: 2, z: .inf}\n", "c.yaml:3: mount", "inf"),
        (HEAD + "residuals: {rms_m: .inf}\n", "c.yaml:4: residuals", "inf"),
        (HEAD + "residuals: {rms_px: .nan}\n", "c.yaml:4: residuals", "nan"),
    ],
)
def test_mount_and_residuals_must_be_finite(text: str, start: str, shown: str) -> None:
    message = _refused(text)
    assert message.startswith(start) and shown in message


# --- pose changes (8.2.2) -----------------------------------------------------------------------

@pytest.mark.parametrize("change", [PoseChange(np.nan, 0, 0), PoseChange(0, np.inf, 0), PoseChange(0, 0, -np.inf)])
def test_a_non_finite_pose_change_is_refused_by_name(change: PoseChange) -> None:
    with pytest.raises(ValueError, match="pose change must be finite") as err:
        apply_to_fit(change, Fit(0.001, 0.05, 1.8, valid_length=30.0))
    assert repr(change) in str(err.value)


@pytest.mark.filterwarnings("error")
def test_a_huge_pose_change_samples_a_bounded_number_of_points() -> None:
    f = Fit(0.001, 0.05, 1.8, valid_length=30.0)
    # 100 km: unbounded sampling took 40 MB here, bounded it needs far less than 1 MB. Checked
    # first so that a regression fails here, before it tries terabytes at 1e12 m.
    apply_to_fit(PoseChange(dy=1.0), f)  # once first, so one-time allocations are not counted
    tracemalloc.start()
    try:
        apply_to_fit(PoseChange(dy=1e5), f)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1_000_000
    # A pure translation is exact whatever its size: x' = f(y' + dy) - dx.
    dx = dy = 1e12
    g = apply_to_fit(PoseChange(dx, dy, 0.0), f)
    want = [f.a, 2 * f.a * dy + f.b, f.a * dy**2 + f.b * dy + f.c - dx]
    assert np.allclose(g.coeffs, want, rtol=1e-9, atol=1e-9) and g.valid_length == 0.0


# --- merging (A3) ---------------------------------------------------------------------------------

@pytest.mark.parametrize("bad", [Fit(np.nan, 0.0, 0.0, valid_length=30.0), Fit(0.0, 0.0, np.inf, valid_length=30.0),
                                 Fit(0.0, 0.0, 0.0, valid_length=np.nan)])
@pytest.mark.parametrize("force", [False, True])
def test_a_non_finite_fit_aborts_the_merge(bad: Fit, force: bool) -> None:
    good = Fit(0.0, 0.01, 0.1, valid_length=30.0)
    with np.errstate(all="raise"):
        assert merge_fits(bad, good, force=force).aborted
        assert merge_fits(good, bad, force=force).aborted


def test_a_forced_merge_whose_distances_overflow_aborts() -> None:
    # Finite but huge fits: the closest-point distances overflow and their variance is NaN.
    with np.errstate(over="ignore", invalid="ignore"):
        result = merge_fits(Fit(1e300, 0, 0, valid_length=30.0), Fit(-1e300, 0, 0, valid_length=30.0), force=True)
    assert result.aborted


# --- RANSAC (A4) --------------------------------------------------------------------------------

def test_ransac_names_x_and_y_of_different_lengths() -> None:
    with pytest.raises(ValueError, match="x and y differ in length: 5 vs 4"):
        ransac_fit(np.zeros(5), np.arange(4.0), rng=np.random.default_rng(1))
