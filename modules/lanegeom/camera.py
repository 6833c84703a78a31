"""Camera model and calibration: image (i right, j down) <-> local ground (x right, y forward).

Thesis Appendix B: DEXTER calibrated each camera from i,j / x,y point pairs, giving a transform
from pixels to the local ground plane. `CameraCalibration` holds that transform as a ground
homography on *undistorted* pixels, plus optional intrinsics and lens distortion (from
chessboards), so raw pixels map to the ground too. `PinholeCamera` builds the same thing from a
mounting pose and lens/sensor data; the simulator renders through it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from modules.lanegeom.fit import DEFAULT_STEP, Fit, polyfit_xy, sample_points
from modules.lanegeom.rotation import OPTICAL_IN_BODY, Mount


@dataclass(frozen=True, slots=True)
class Intrinsics:
    """Pinhole intrinsics in pixels."""

    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_lens(cls, focal_mm: float, sensor_mm: tuple[float, float], size: tuple[int, int]) -> Intrinsics:
        """From focal length and sensor size, e.g. DEXTER's 1/4" CCD: (3.6, 2.7) mm, 640x480."""
        (sw, sh), (w, h) = sensor_mm, size
        return cls(fx=focal_mm * w / sw, fy=focal_mm * h / sh, cx=(w - 1) / 2.0, cy=(h - 1) / 2.0)

    @classmethod
    def from_matrix(cls, k: np.ndarray) -> Intrinsics:
        k = np.asarray(k, dtype=float)
        return cls(fx=float(k[0, 0]), fy=float(k[1, 1]), cx=float(k[0, 2]), cy=float(k[1, 2]))

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, slots=True)
class PinholeCamera:
    """An ideal camera at `mount` on the vehicle; ground is the plane z = 0 of the local frame."""

    intrinsics: Intrinsics
    mount: Mount
    size: tuple[int, int]  # (width, height) px

    def world_to_camera(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, t) with X_cam = R @ X_vehicle + t (OpenCV optical axes)."""
        r_vc = self.mount.body_to_vehicle() @ OPTICAL_IN_BODY
        rot = r_vc.T
        return rot, -rot @ self.mount.position

    def project(self, points_xyz: np.ndarray) -> np.ndarray:
        """`(n, 2)` pixels of `(n, 3)` vehicle-frame points; NaN for points behind the camera."""
        rot, t = self.world_to_camera()
        cam = np.asarray(points_xyz, dtype=float) @ rot.T + t
        uvw = cam @ self.intrinsics.matrix.T
        with np.errstate(divide="ignore", invalid="ignore"):
            ij = uvw[:, :2] / uvw[:, 2:3]
        ij[cam[:, 2] <= 0] = np.nan
        return ij

    def ground_to_image_homography(self) -> np.ndarray:
        """3x3 H with [i, j, 1] ~ H @ [x, y, 1] for ground points (z = 0)."""
        rot, t = self.world_to_camera()
        h = self.intrinsics.matrix @ np.column_stack([rot[:, 0], rot[:, 1], t])
        # Scale by |h22| only: the sign keeps w = depth > 0 for ground in front of the lens.
        return h / abs(h[2, 2]) if abs(h[2, 2]) > 1e-12 else h

    def calibration(self, calibration_id: str = "") -> CameraCalibration:
        """The equivalent distortion-free calibration (what detectors use)."""
        h_gi = self.ground_to_image_homography()
        return CameraCalibration(
            calibration_id=calibration_id, size=self.size,
            ground_from_image=_normalised(np.linalg.inv(h_gi)), camera_matrix=self.intrinsics.matrix,
            distortion=np.zeros(5), mount=self.mount,
        )


@dataclass(slots=True)
class CameraCalibration:
    """A camera's image <-> local ground mapping (Appendix B).

    `ground_from_image` maps undistorted pixels [i, j, 1] to ground [x, y, 1] (up to scale); it
    is None for an intrinsics-only calibration (chessboards, no ground yet).
    Without `camera_matrix` / `distortion`, pixels are taken as undistorted.
    """

    calibration_id: str
    size: tuple[int, int]
    ground_from_image: np.ndarray | None
    camera_matrix: np.ndarray | None = None
    distortion: np.ndarray | None = None
    mount: Mount | None = None
    residuals: dict[str, float] = field(default_factory=dict)
    notes: str = ""

    @property
    def image_from_ground(self) -> np.ndarray:
        return np.linalg.inv(self._ground())

    def _ground(self) -> np.ndarray:
        if self.ground_from_image is None:
            raise ValueError(f"calibration {self.calibration_id!r} has no ground homography (intrinsics only)")
        return self.ground_from_image

    @property
    def distorted(self) -> bool:
        return self.camera_matrix is not None and self.distortion is not None and bool(np.any(self.distortion))

    def undistort_pixels(self, ij: np.ndarray) -> np.ndarray:
        """Raw pixels -> undistorted pixels (same camera matrix)."""
        ij = np.asarray(ij, dtype=float).reshape(-1, 2)
        if not self.distorted or ij.size == 0:
            return ij.copy()
        import cv2

        k = np.asarray(self.camera_matrix, dtype=float)
        # More iterations than undistortPoints' default 5, which leaves pixels of error near the
        # corners of strongly distorted lenses.
        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-10)
        out = cv2.undistortPoints(ij.reshape(-1, 1, 2), k, np.asarray(self.distortion, dtype=float), R=None, P=k, criteria=criteria)
        return out.reshape(-1, 2)

    def distort_pixels(self, ij: np.ndarray) -> np.ndarray:
        """Undistorted pixels -> raw pixels (the lens model applied)."""
        ij = np.asarray(ij, dtype=float).reshape(-1, 2)
        if not self.distorted or ij.size == 0:
            return ij.copy()
        import cv2

        k = np.asarray(self.camera_matrix, dtype=float)
        ok = np.all(np.isfinite(ij), axis=1)
        out = np.full_like(ij, np.nan)
        if ok.any():
            norm = np.column_stack([(ij[ok, 0] - k[0, 2]) / k[0, 0], (ij[ok, 1] - k[1, 2]) / k[1, 1], np.ones(ok.sum())])
            proj, _ = cv2.projectPoints(norm.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), k, np.asarray(self.distortion, dtype=float))
            out[ok] = proj.reshape(-1, 2)
            # The polynomial lens model folds points far outside the field of view back into
            # the image; keep only points that undistort back to where they came from.
            back = self.undistort_pixels(out[ok])
            folded = np.linalg.norm(back - ij[ok], axis=1) > 0.5
            out[np.flatnonzero(ok)[folded]] = np.nan
        return out

    def image_to_ground(self, ij: np.ndarray, undistorted: bool = False) -> np.ndarray:
        """`(n, 2)` pixels -> `(n, 2)` ground (x, y) m; NaN above the horizon."""
        pts = np.asarray(ij, dtype=float).reshape(-1, 2)
        if not undistorted:
            pts = self.undistort_pixels(pts)
        return _apply_homography(self._ground(), pts)

    def ground_to_image(self, xy: np.ndarray, undistorted: bool = False) -> np.ndarray:
        """`(n, 2)` ground (x, y) m -> `(n, 2)` pixels; NaN behind the camera."""
        ij = _apply_homography(self.image_from_ground, np.asarray(xy, dtype=float).reshape(-1, 2))
        return ij if undistorted else self.distort_pixels(ij)

    def fit_to_image(self, fit: Fit, step: float = DEFAULT_STEP, length: float | None = None) -> np.ndarray:
        """Pixels `(n, 2)` along a fit from its start out to its valid length (or `length`);
        points behind the camera or outside the image are dropped."""
        ij = self.ground_to_image(sample_points(fit.coeffs, fit.valid_length if length is None else length, step, fit.start))
        w, h = self.size
        with np.errstate(invalid="ignore"):
            inside = (ij[:, 0] >= 0) & (ij[:, 0] <= w - 1) & (ij[:, 1] >= 0) & (ij[:, 1] <= h - 1)
        return ij[inside]

    def fit_from_image(self, ij: np.ndarray, order: int = 2, **fields) -> Fit:
        """A fit through image points mapped to the ground; valid length = farthest point (7.2.3)."""
        xy = self.image_to_ground(ij)
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        a, b, c = polyfit_xy(xy[:, 0], xy[:, 1], order)
        fields.setdefault("valid_length", float(xy[:, 1].max()))
        return Fit(a=float(a), b=float(b), c=float(c), **fields)


def orient_homography(ground_from_image: np.ndarray, pixels: np.ndarray) -> np.ndarray:
    """Scale a homography (defined up to sign) so w > 0 at `pixels` known to see the ground."""
    h = np.asarray(ground_from_image, dtype=float)
    w = np.asarray(pixels, dtype=float).reshape(-1, 2) @ h[2, :2] + h[2, 2]
    sign = 1.0 if np.median(w) >= 0 else -1.0
    return sign * h / np.abs(h).max()


def _apply_homography(h: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Points through a 3x3 homography; NaN where the result lies at or behind infinity."""
    hom = pts @ h[:, :2].T + h[:, 2]
    w = hom[:, 2:3]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = hom[:, :2] / w
    out[(w[:, 0] <= 0) | ~np.isfinite(w[:, 0])] = np.nan
    return out


def _normalised(h: np.ndarray) -> np.ndarray:
    """Scale by the largest |entry| (sign kept) so files show readable numbers."""
    return h / np.abs(h).max()
