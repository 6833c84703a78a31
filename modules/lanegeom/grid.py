"""The calibration check picture of thesis Figure 35: a 1 m grid of ground points on an image."""

from __future__ import annotations

import numpy as np

from modules.lanegeom.camera import CameraCalibration


def ground_grid(x_range: tuple[float, float] = (-8.0, 8.0), y_range: tuple[float, float] = (0.0, 40.0), spacing: float = 1.0) -> np.ndarray:
    """`(n, 2)` ground points every `spacing` metres."""
    xs = np.arange(x_range[0], x_range[1] + 1e-9, spacing)
    ys = np.arange(y_range[0], y_range[1] + 1e-9, spacing)
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel()])


def draw_ground_grid(
    image_bgr: np.ndarray,
    cal: CameraCalibration,
    x_range: tuple[float, float] = (-8.0, 8.0),
    y_range: tuple[float, float] = (0.0, 40.0),
    spacing: float = 1.0,
) -> np.ndarray:
    """A copy of the (raw) image with the grid points drawn; every 5 m in y labelled."""
    import cv2

    out = image_bgr.copy()
    pts = ground_grid(x_range, y_range, spacing)
    ij = cal.ground_to_image(pts)
    h, w = out.shape[:2]
    for (x, y), (i, j) in zip(pts, ij, strict=True):
        if not (np.isfinite(i) and np.isfinite(j) and 0 <= i < w and 0 <= j < h):
            continue
        colour = (0, 0, 255) if abs(x) < 1e-9 else (0, 255, 0)
        cv2.circle(out, (int(round(i)), int(round(j))), 3, colour, -1, lineType=cv2.LINE_AA)
        if abs(x - x_range[0]) < 1e-9 and abs(y % 5.0) < 1e-9:
            cv2.putText(out, f"{y:.0f} m", (int(i) + 6, int(j) + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 0), 1, cv2.LINE_AA)
    return out
