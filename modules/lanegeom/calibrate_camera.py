"""Camera calibration routines, thesis Appendix B, on OpenCV.

- `homography_from_pairs`: DEXTER's method, i,j / x,y point pairs -> a ground homography
  (RANSAC), with residuals in metres (on the ground) and pixels (in the image).
- `calibrate_chessboards`: intrinsics and lens distortion from chessboard photos.
Given both, the homography is fitted on undistorted pixels, so a raw image maps to the ground.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from modules.lanegeom.camera import CameraCalibration, orient_homography


@dataclass(slots=True)
class ChessboardResult:
    """Intrinsics from chessboards; `found` / `missing` / `skipped` name the photos."""

    camera_matrix: np.ndarray
    distortion: np.ndarray
    rms_px: float
    size: tuple[int, int]
    found: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)  # another image size: left out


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


MIN_BOARDS = 3  # fewer views leave the distortion model unconstrained
MAX_RMS_PX = 2.0  # a real board set gives about 1 px; a wrong --pattern gives 5-25 px
ENOUGH_BOARDS = 10  # this many boards constrain the fit whatever share of the photos they are
SIZE_SLACK_PX = 2  # some sets have photos a pixel or two off: same pixel grid, so they count


def calibrate_chessboards(
    images: list[tuple[str, np.ndarray]], pattern: tuple[int, int] = (9, 6), square: float = 1.0,
    progress: Callable[[str], None] | None = None,
) -> ChessboardResult:
    """Intrinsics and distortion (k1, k2, p1, p2, k3) from named grey or colour images.

    The image size is the most common one; photos a pixel or two off (some sets have them)
    still count, because their corners are in the same pixel grid. Photos of another size
    (another camera, a resized copy) are left out, named in `skipped`, and told to `progress`,
    which also hears one line a photo. Raises ValueError when fewer than `MIN_BOARDS` boards are
    found, or when the RMS reprojection error is above `MAX_RMS_PX` (a wrong pattern finds
    "boards" in the squares that do not fit one camera).
    """
    import cv2

    tell = progress or (lambda _line: None)
    cols, rows = pattern
    board = np.zeros((cols * rows, 3), np.float32)
    board[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square
    sizes = [(image.shape[1], image.shape[0]) for _, image in images]
    size = max(set(sizes), key=sizes.count)
    obj, img, found, missing, skipped = [], [], [], [], []
    for n, ((name, image), got) in enumerate(zip(images, sizes, strict=True), start=1):
        label = name.rsplit("/", 1)[-1]
        if max(abs(got[0] - size[0]), abs(got[1] - size[1])) > SIZE_SLACK_PX:
            skipped.append(name)
            tell(f"{label}: left out, {got[0]}x{got[1]} is not the photos' size {size[0]}x{size[1]} ({n}/{len(images)})")
            continue
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        corners = find_chessboard(gray, pattern)
        tell(f"{label}: board {'found' if corners is not None else 'not found'} ({n}/{len(images)})")
        if corners is None:
            missing.append(name)
            continue
        found.append(name)
        obj.append(board)
        img.append(corners.astype(np.float32).reshape(-1, 1, 2))
    usable = len(images) - len(skipped)
    # A wrong --pattern also matches a corner of the real board in a few photos, and those few
    # can reproject well (7x5 on a 9x6 set: 3 of 20 boards at 1.2 px, k1 -0.96 against the
    # true -0.27): with few boards, most of the photos must show one.
    need = MIN_BOARDS if len(found) >= ENOUGH_BOARDS else max(MIN_BOARDS, (usable + 1) // 2)
    if len(found) < need:
        left_out = f" ({len(skipped)} of another size left out)" if skipped else ""
        raise ValueError(f"chessboard {cols}x{rows} found in only {len(found)} of {len(images)} images{left_out}; "
                         f"need {need} (is --pattern the board's inner corners, COLSxROWS?)")
    rms, k, dist, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
    if not (np.isfinite(rms) and rms <= MAX_RMS_PX):
        raise ValueError(f"chessboard {cols}x{rows}: RMS reprojection error {rms:.2f} px is above {MAX_RMS_PX:g} px "
                         "(is --pattern the board's inner corners, COLSxROWS?)")
    return ChessboardResult(np.asarray(k), np.asarray(dist).ravel(), float(rms), size, found, missing, skipped)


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
    # NaN compares False, so a NaN homography (from values near the float limit) needs its own test.
    if h is None or not np.all(np.isfinite(h)) or abs(np.linalg.det(h)) < 1e-300:
        raise ValueError("no finite homography fits these point pairs (are four of them collinear?)")
    inl = mask.ravel().astype(bool)
    cal.ground_from_image = orient_homography(np.linalg.inv(h), und[inl])
    cal.residuals = pair_residuals(cal, ij[inl], xy[inl])
    if not (np.all(np.isfinite(cal.ground_from_image)) and all(np.isfinite(list(cal.residuals.values())))):
        raise ValueError("the homography of these point pairs is not finite (are the values sane?)")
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
