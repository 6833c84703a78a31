"""A ground homography from straight-road frames, for cameras without measured ground points.

Thesis Appendix B calibrates from measured i,j / x,y pairs. Public datasets (the Udacity camera)
have no such pairs, so we use what a straight road gives: its two lane lines are parallel and a
known distance apart (3.7 m on US highways).

1. Undistort (intrinsics from chessboards), find the two lane lines (bright or yellow paint in
   the road area, one line per image half, fitted by RANSAC (A4) as i = m*j + q).
2. Their intersection is the vanishing point of the road direction d = K^-1 v.
3. Assume no roll (the camera's x axis parallel to the road surface): ground normal
   n = d x (1, 0, 0). Each image line back-projects to a plane through the camera; where that
   plane meets the ground at height h gives the line's lateral offset, proportional to h.
   The known lane width fixes h.
4. Local frame: origin on the ground below the camera, +y along the road, +x right, so the mount
   is (0, 0, h, pitch, 0, yaw) and the homography follows from the pinhole model.

Assumptions to keep in mind: the car drives parallel to the lane (yaw is measured relative to the
road), the road is flat, and roll is zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from modules.lanegeom.camera import CameraCalibration, Intrinsics, PinholeCamera
from modules.lanegeom.ransac import RansacParams, ransac_fit
from modules.lanegeom.rotation import Mount

US_LANE_WIDTH = 3.7  # m
# A lane line is a strip: on real road frames 89-100% of a side's paint lies within 15 px of the
# fitted line; on a frame without lanes (a chessboard photo: a white wall) 14-22%.
LINE_BAND_PX = 15.0
MIN_LINE_SUPPORT = 0.5
CAMERA_HEIGHT_M = (0.3, 5.0)  # a car's camera; outside it the lines were not this lane


@dataclass(frozen=True, slots=True)
class LaneLines:
    """Two image lines i = m*j + q (undistorted pixels), left and right lane line."""

    left: tuple[float, float]
    right: tuple[float, float]

    def homogeneous(self) -> tuple[np.ndarray, np.ndarray]:
        # i - m*j - q = 0  ->  [1, -m, -q] . [i, j, 1] = 0
        return tuple(np.array([1.0, -m, -q]) for m, q in (self.left, self.right))


@dataclass(frozen=True, slots=True)
class RoadRegion:
    """Where to look for lane paint, as fractions of the image (rows top/bottom, trapezoid)."""

    top: float = 0.64
    bottom: float = 0.92  # above the bonnet
    top_half_width: float = 0.08
    bottom_half_width: float = 0.45


def find_lane_lines(image_bgr: np.ndarray, region: RoadRegion | None = None, seed: int = 0) -> LaneLines:
    """The left and right lane lines of an undistorted straight-road BGR frame.

    Paint = yellow (HLS saturation high, hue 15-35) or white (lightness high); one RANSAC
    straight line per image half. Raises ValueError when a side has too little paint, or when
    its paint is not a line (less than `MIN_LINE_SUPPORT` of it within `LINE_BAND_PX`).
    """
    import cv2

    r = region or RoadRegion()
    h, w = image_bgr.shape[:2]
    hls = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2HLS)
    hue, light, sat = hls[..., 0], hls[..., 1], hls[..., 2]
    paint = ((sat > 100) & (hue > 12) & (hue < 35) & (light > 80)) | (light > 200)
    jj, ii = np.nonzero(paint)
    top, bottom = r.top * h, r.bottom * h
    frac = np.clip((jj - top) / (bottom - top), 0, 1)
    half = (r.top_half_width + frac * (r.bottom_half_width - r.top_half_width)) * w
    inside = (jj >= top) & (jj <= bottom) & (np.abs(ii - w / 2) <= half)
    jj, ii = jj[inside].astype(float), ii[inside].astype(float)
    params = RansacParams(order=1, n_hypotheses=300, cutoff_min=3.0, cutoff_max=3.0, top_k=1,
                          dist_min=top, dist_max=bottom)
    lines = []
    for side, sel in (("left", ii < w / 2), ("right", ii >= w / 2)):
        if sel.sum() < 20:
            raise ValueError(f"too little lane paint on the {side} side ({int(sel.sum())} pixels)")
        best = ransac_fit(ii[sel], jj[sel], params, np.random.default_rng(seed))[0]
        m, q = float(best.coeffs[1]), float(best.coeffs[2])
        support = float(np.mean(np.abs(ii[sel] - (m * jj[sel] + q)) <= LINE_BAND_PX))
        if support < MIN_LINE_SUPPORT:
            raise ValueError(f"no lane line on the {side} side: only {support:.0%} of its bright or yellow pixels "
                             f"lie along one line (a lane line needs {MIN_LINE_SUPPORT:.0%})")
        lines.append((m, q))
    return LaneLines(left=lines[0], right=lines[1])


@dataclass(frozen=True, slots=True)
class LaneGeometry:
    """What one straight-road frame tells: road direction and ground normal in camera axes, and
    the camera height implied by the lane width."""

    direction: np.ndarray
    normal: np.ndarray
    height: float


def lane_geometry(lines: LaneLines, camera_matrix: np.ndarray, lane_width: float = US_LANE_WIDTH) -> LaneGeometry:
    """Steps 2-3 of the module docstring for one frame."""
    k = np.asarray(camera_matrix, dtype=float)
    l_left, l_right = lines.homogeneous()
    v = np.cross(l_left, l_right)
    d = np.linalg.solve(k, v)
    d = d / np.linalg.norm(d) * np.sign(d[2])  # towards the front of the camera
    n = np.cross(d, [1.0, 0.0, 0.0])
    n = n / np.linalg.norm(n)
    n = n if n[1] < 0 else -n  # up is image-up, -y in OpenCV camera axes
    e = np.cross(d, n)  # right = forward x up
    offsets = []
    for line in (l_left, l_right):
        m = k.T @ line  # normal of the plane through the camera and the image line
        offsets.append(float(m @ n) / float(m @ e))  # lateral offset per metre of height
    per_metre = abs(offsets[1] - offsets[0])
    height = lane_width / per_metre
    lo, hi = CAMERA_HEIGHT_M
    if not lo <= height <= hi:
        raise ValueError(f"the lane lines give a camera {height:.2f} m above the road, outside {lo:g}-{hi:g} m: "
                         "not a lane of this width")
    return LaneGeometry(direction=d, normal=n, height=height)


def calibration_from_lanes(
    geometries: list[LaneGeometry],
    camera_matrix: np.ndarray,
    distortion: np.ndarray | None,
    size: tuple[int, int],
    calibration_id: str = "",
) -> CameraCalibration:
    """Average the frames' road direction and height into a mount, then a calibration (step 4)."""
    d = np.mean([g.direction for g in geometries], axis=0)
    d /= np.linalg.norm(d)
    height = float(np.mean([g.height for g in geometries]))
    # Camera boresight (0, 0, 1) in vehicle axes is (e_z, d_z, n_z) for right e, forward d, up n.
    n = np.cross(d, [1.0, 0.0, 0.0])
    n = n / np.linalg.norm(n) * (1 if n[1] < 0 else -1)
    e = np.cross(d, n)
    pitch = float(np.degrees(np.arcsin(n[2])))
    yaw = float(np.degrees(np.arctan2(e[2], d[2])))
    mount = Mount(x=0.0, y=0.0, z=height, pitch=pitch, roll=0.0, yaw=yaw)
    cam = PinholeCamera(Intrinsics.from_matrix(camera_matrix), mount, size)
    cal = cam.calibration(calibration_id)
    cal.camera_matrix = np.asarray(camera_matrix, dtype=float)
    cal.distortion = None if distortion is None else np.asarray(distortion, dtype=float)
    heights = [g.height for g in geometries]
    cal.residuals = {"camera_height_m": height, "height_spread_m": float(np.ptp(heights)), "frames": float(len(heights))}
    return cal
