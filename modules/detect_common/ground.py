"""Pixels of a downsampled working image to the local ground and back (Appendix B, C).

Detectors work on reduced images (thesis 6.2, 7.1); the calibration is for the full frame, so
working pixels are scaled to full-frame pixels (pixel centres kept) before mapping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from modules.lanegeom import CameraCalibration


@dataclass(frozen=True, slots=True)
class ScaledView:
    """A calibration seen through an image resized by `scale` (working px = full px * scale)."""

    cal: CameraCalibration
    sx: float
    sy: float

    @classmethod
    def of(cls, cal: CameraCalibration, full: tuple[int, int], work: tuple[int, int]) -> ScaledView:
        """`full` and `work` are (width, height) of the frame and the working image."""
        return cls(cal, work[0] / full[0], work[1] / full[1])

    def to_full(self, ij: np.ndarray) -> np.ndarray:
        inv = np.array([1.0 / self.sx, 1.0 / self.sy])
        return (np.asarray(ij, dtype=float).reshape(-1, 2) + 0.5) * inv - 0.5

    def to_work(self, ij: np.ndarray) -> np.ndarray:
        ij = np.asarray(ij, dtype=float).reshape(-1, 2)
        return np.column_stack([(ij[:, 0] + 0.5) * self.sx - 0.5, (ij[:, 1] + 0.5) * self.sy - 0.5])

    def to_ground(self, ij_work: np.ndarray) -> np.ndarray:
        """(n, 2) working pixels -> (n, 2) ground x, y (NaN above the horizon)."""
        return self.cal.image_to_ground(self.to_full(ij_work))

    def to_image(self, xy: np.ndarray) -> np.ndarray:
        """(n, 2) ground x, y -> working pixels (NaN behind the camera)."""
        return self.to_work(self.cal.ground_to_image(xy))


#: How far a frame's aspect ratio may differ from its calibration's (a 4:2:2 camera node
#: crops an odd width by one pixel: 0.16 % at 640).
ASPECT_TOLERANCE = 0.01


def frame_size_problem(cal: CameraCalibration, width: int, height: int) -> str | None:
    """Why a `width` x `height` frame cannot be mapped with `cal`, or None.

    A frame may be the calibrated one scaled (a half-size stream: `ScaledView` maps it), so
    only the aspect ratio must match; another shape would be stretched onto the ground and
    give wrong lines (QA: a 3x3000 image gave two "lines" against a 1280x720 calibration).
    """
    cw, ch = int(cal.size[0]), int(cal.size[1])
    if width < 1 or height < 1:
        return f"a {width}x{height} frame has no pixels"
    if abs((width / height) / (cw / ch) - 1.0) > ASPECT_TOLERANCE:
        return (f"a {width}x{height} frame does not have the shape of calibration "
                f"{cal.calibration_id!r} ({cw}x{ch}; a scaled frame keeps its aspect ratio)")
    return None


def in_range(xy: np.ndarray, near: float, far: float, half_width: float) -> np.ndarray:
    """Mask of finite ground points with near <= y <= far and |x| <= half_width."""
    ok = np.all(np.isfinite(xy), axis=1)
    y = np.where(ok, xy[:, 1], -1.0)
    x = np.where(ok, xy[:, 0], 1e9)
    return ok & (y >= near) & (y <= far) & (np.abs(x) <= half_width)


def take_pixels(grid: np.ndarray, ij: np.ndarray) -> np.ndarray:
    """`grid[j, i]` of (n, 2) integer working pixels (i column, j row) of an (h, w, k) grid, by
    `np.take` on the flattened grid: indexing by row and column arrays is numpy's slow path,
    several times slower on the few thousand pixels of a frame."""
    h, w = grid.shape[:2]
    ij = np.asarray(ij).astype(np.intp, copy=False)
    return np.take(grid.reshape(h * w, -1), ij[:, 1] * w + ij[:, 0], axis=0)


class GroundTable:
    """Ground x, y of every pixel of a working image, computed once per calibration and size
    (the per-curve mapping is then an index, not a homography and undistortion per curve)."""

    def __init__(self, view: ScaledView, width: int, height: int) -> None:
        jj, ii = np.mgrid[0:height, 0:width]
        xy = view.to_ground(np.column_stack([ii.ravel(), jj.ravel()]))
        self.view = view
        self.shape = (height, width)
        self.xy = xy.reshape(height, width, 2)

    def lookup(self, ij: np.ndarray) -> np.ndarray:
        """(n, 2) integer working pixels -> (n, 2) ground x, y."""
        return take_pixels(self.xy, ij)


class TableCache:
    """One GroundTable per (calibration, working size); a detector keeps one of these."""

    def __init__(self) -> None:
        self._cal: CameraCalibration | None = None
        self._table: GroundTable | None = None

    def get(self, cal: CameraCalibration, width: int, height: int) -> GroundTable:
        t = self._table
        if t is None or cal is not self._cal or t.shape != (height, width):
            view = ScaledView.of(cal, cal.size, (width, height))
            self._table, self._cal = GroundTable(view, width, height), cal
        assert self._table is not None
        return self._table
