"""Pinhole camera model, ground homography, distortion and fit projection (Appendix B)."""

import numpy as np
import pytest

from modules.lanegeom.calibrate_camera import homography_from_pairs
from modules.lanegeom.camera import CameraCalibration, Intrinsics, PinholeCamera
from modules.lanegeom.fit import Fit
from modules.lanegeom.rotation import Mount

# DEXTER's front camera: 1/4" CCD (3.6 x 2.7 mm), 640x480, a 6 mm lens (thesis 4.2).
DEXTER = PinholeCamera(Intrinsics.from_lens(6.0, (3.6, 2.7), (640, 480)), Mount(x=0.3, y=2.0, z=1.9, pitch=-7.0, roll=0.5, yaw=1.0), (640, 480))


def test_intrinsics_from_lens():
    k = Intrinsics.from_lens(6.0, (3.6, 2.7), (640, 480))
    assert (k.fx, k.fy, k.cx, k.cy) == pytest.approx((1066.667, 1066.667, 319.5, 239.5), abs=1e-3)


def test_homography_agrees_with_full_projection_and_round_trips():
    rng = np.random.default_rng(0)
    xy = np.column_stack([rng.uniform(-6, 6, 200), rng.uniform(6, 60, 200)])
    ij = DEXTER.project(np.column_stack([xy, np.zeros(200)]))
    cal = DEXTER.calibration("front")
    assert np.allclose(cal.ground_to_image(xy), ij, atol=1e-6)
    assert np.allclose(cal.image_to_ground(ij), xy, atol=1e-6)


def test_camera_geometry_signs():
    level = PinholeCamera(DEXTER.intrinsics, Mount(z=1.5, pitch=-10.0), (640, 480))
    ij = level.project(np.array([[0.0, 5.0, 0.0], [2.0, 5.0, 0.0], [0.0, 5.0, 1.5], [0.0, -5.0, 0.0], [0.0, 20.0, 0.0]]))
    # 5 m ahead the ground is 16.7 deg down, below the boresight (10 deg down); 20 m: 4.3 deg, above.
    assert ij[0, 0] == pytest.approx(319.5) and ij[0, 1] > 239.5 > ij[4, 1]
    assert ij[1, 0] > ij[0, 0]  # right of the car: right in the image
    assert ij[2, 1] < ij[0, 1]  # higher up: higher in the image
    assert np.all(np.isnan(ij[3]))  # behind the camera
    yawed = PinholeCamera(DEXTER.intrinsics, Mount(z=1.5, pitch=-10.0, yaw=5.0), (640, 480))
    assert yawed.project(np.array([[0.0, 20.0, 0.0]]))[0, 0] < 319.5  # turned right: the road moves left
    cal = level.calibration()
    assert np.all(np.isnan(cal.image_to_ground(np.array([[320.0, 0.0]]))))  # above the horizon


def test_distortion_round_trip_and_no_folding():
    k = np.array([[1160.0, 0, 677.0], [0, 1155.0, 390.0], [0, 0, 1]])
    cal = CameraCalibration("u", (1280, 720), np.eye(3), k, np.array([-0.27, 0.084, -3e-4, 3e-4, -0.15]))
    ii, jj = np.meshgrid(np.linspace(0, 1279, 40), np.linspace(0, 719, 25))
    raw = np.column_stack([ii.ravel(), jj.ravel()])
    assert np.abs(cal.distort_pixels(cal.undistort_pixels(raw)) - raw).max() < 1e-3
    # A point far outside the field of view would fold back into the image; it must not.
    assert np.all(np.isnan(cal.distort_pixels(np.array([[-3000.0, 390.0]]))))


def test_fit_to_image_and_back():
    cal = DEXTER.calibration()
    f = Fit(0.002, -0.03, 1.8, valid_length=40.0, start=6.0)
    ij = cal.fit_to_image(f)
    assert len(ij) == 33 and np.all((ij >= 0) & (ij < [640, 480]))  # the 6 and 7 m points are off the image
    back = cal.fit_from_image(ij)
    assert np.allclose(back.coeffs, f.coeffs, atol=1e-8) and back.valid_length == pytest.approx(40.0)


def test_homography_from_pairs_residuals_and_outlier():
    rng = np.random.default_rng(1)
    xy = np.column_stack([rng.uniform(-4, 4, 30), rng.uniform(6, 30, 30)])
    ij = DEXTER.calibration().ground_to_image(xy) + rng.normal(0, 0.5, (30, 2))
    ij[0] += [80.0, -60.0]  # one badly marked pixel
    cal = homography_from_pairs(ij, xy, (640, 480), "front", ransac_threshold=3.0)
    r = cal.residuals
    assert r["inliers"] == 29 and r["pairs"] == 30
    assert r["rms_px"] < 1.0 and r["rms_m"] < 0.2
    test_xy = np.array([[0.0, 15.0], [3.0, 25.0]])
    assert np.abs(cal.image_to_ground(DEXTER.calibration().ground_to_image(test_xy)) - test_xy).max() < 0.2
