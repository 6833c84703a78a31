"""Camera calibration routines, thesis Appendix B, on OpenCV.

- `homography_from_pairs`: DEXTER's method, i,j / x,y point pairs -> a ground homography
  (RANSAC), with residuals in metres (on the ground) and pixels (in the image).
- `calibrate_chessboards`: intrinsics and lens distortion from chessboard photos.
Given both, the homography is fitted on undistorted pixels, so a raw image maps to the ground.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from modules.lanegeom.camera import CameraCalibration, orient_homography


@dataclass(slots=True)
class ChessboardResult:
    """Intrinsics from chessboards; `found` / `missing` name the photos."""

    camera_matrix: np.ndarray
    distortion: np.ndarray
    rms_px: float
    size: tuple[int, int]
    found: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)


def find_chessboard(gray: np.ndarray, pattern: tuple[int, int]) -> np.ndarray | None:
    """`(n, 2)` sub-pixel inner corners of a `pattern` (cols, rows) board, or None.

    The classic detector with sub-pixel refinement first; the sector-based detector
    (findChessboardCornersSB) as a fallback, which finds boards cut by the image edge less often
    but copes with blur and uneven light better.
    """
    import cv2

    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    ok, corners = cv2.findChessboardCorners(gray, pattern, flags=flags)
    if ok:
        criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)
        corners = cv2.cornerSubPix(gray, corners, (11, 11), (-1, -1), criteria)
        return corners.reshape(-1, 2).astype(np.float64)
    ok, corners = cv2.findChessboardCornersSB(gray, pattern, flags=cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY)
    return corners.reshape(-1, 2).astype(np.float64) if ok else None


def calibrate_chessboards(
    images: list[tuple[str, np.ndarray]], pattern: tuple[int, int] = (9, 6), square: float = 1.0
) -> ChessboardResult:
    """Intrinsics and distortion (k1, k2, p1, p2, k3) from named grey or colour images.

    The image size is the most common one; photos a pixel or two off (some sets have them)
    still count, because their corners are in the same pixel grid. Raises ValueError when fewer
    than 3 boards are found.
    """
    import cv2

    cols, rows = pattern
    board = np.zeros((cols * rows, 3), np.float32)
    board[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square
    obj, img, found, missing, sizes = [], [], [], [], []
    for name, image in images:
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        corners = find_chessboard(gray, pattern)
        if corners is None:
            missing.append(name)
            continue
        found.append(name)
        obj.append(board)
        img.append(corners.astype(np.float32).reshape(-1, 1, 2))
        sizes.append((gray.shape[1], gray.shape[0]))
    if len(found) < 3:
        raise ValueError(f"chessboard {cols}x{rows} found in only {len(found)} of {len(images)} images; need 3")
    size = max(set(sizes), key=sizes.count)
    rms, k, dist, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
    return ChessboardResult(np.asarray(k), np.asarray(dist).ravel(), float(rms), size, found, missing)


def homography_from_pairs(
    ij: np.ndarray,
    xy: np.ndarray,
    size: tuple[int, int],
    calibration_id: str = "",
    camera_matrix: np.ndarray | None = None,
    distortion: np.ndarray | None = None,
    ransac_threshold: float = 3.0,
) -> CameraCalibration:
    """A ground calibration from pixel / local-ground point pairs (Appendix B).

    The homography is fitted ground -> image, with the RANSAC cutoff `ransac_threshold` in
    pixels, because the hand-marked pixels carry the error (the ground points are taped out);
    fitting in metres would let the far points, where a pixel spans metres, dominate.

    Residuals: `rms_m`, `max_m` (pixels mapped to the ground vs measured points), `rms_px`,
    `max_px` (ground points mapped into the image vs marked pixels), over the RANSAC inliers,
    plus `inliers` and `pairs`.
    """
    import cv2

    ij = np.asarray(ij, dtype=float).reshape(-1, 2)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(ij) != len(xy) or len(ij) < 4:
        raise ValueError(f"need at least 4 point pairs of equal count, got {len(ij)} pixels and {len(xy)} ground points")
    cal = CameraCalibration(calibration_id, size, np.eye(3), camera_matrix, distortion)
    und = cal.undistort_pixels(ij)
    h, mask = cv2.findHomography(xy, und, cv2.RANSAC, ransac_threshold)
    if h is None or abs(np.linalg.det(h)) < 1e-300:
        raise ValueError("no homography fits these point pairs (are four of them collinear?)")
    inl = mask.ravel().astype(bool)
    cal.ground_from_image = orient_homography(np.linalg.inv(h), und[inl])
    cal.residuals = pair_residuals(cal, ij[inl], xy[inl])
    cal.residuals.update(inliers=float(inl.sum()), pairs=float(len(ij)))
    return cal


def pair_residuals(cal: CameraCalibration, ij: np.ndarray, xy: np.ndarray) -> dict[str, float]:
    """RMS and max errors of a calibration on point pairs, on the ground (m) and in the image (px)."""
    err_m = np.linalg.norm(cal.image_to_ground(ij) - xy, axis=1)
    err_px = np.linalg.norm(cal.ground_to_image(xy) - ij, axis=1)
    return {
        "rms_m": float(np.sqrt(np.mean(err_m**2))), "max_m": float(err_m.max()),
        "rms_px": float(np.sqrt(np.mean(err_px**2))), "max_px": float(err_px.max()),
    }
