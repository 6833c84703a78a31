"""Overlay pictures in the thesis's style (figures 8-12): curves found (thin red), fits kept
(green, with confidence; thin pale green below 0.3), fits rejected by each filter (one colour per filter, thin), predicted
lines (blue dashes), edge points (yellow dots), and a legend."""

from __future__ import annotations

import cv2
import numpy as np

from modules.detect_common.result import Detection
from modules.lanegeom import CameraCalibration, Fit

CURVE = (0, 0, 255)
KEPT = (0, 220, 0)
WEAK = (120, 200, 120)
PREDICTED = (255, 120, 0)
POINTS = (0, 230, 255)
STAGE_COLOURS = {
    "simple": (120, 120, 120), "breakup": (200, 0, 200), "range": (90, 90, 160),
    "fit_mse": (0, 140, 255), "expectation": (255, 0, 255), "endpoint": (160, 160, 0),
    "ransac": (60, 60, 60),
}


def _poly(img: np.ndarray, ij: np.ndarray, colour: tuple[int, int, int], thick: int) -> None:
    ij = ij[np.all(np.isfinite(ij), axis=1)]
    if len(ij) >= 2:
        cv2.polylines(img, [np.round(ij).astype(np.int32).reshape(-1, 1, 2)], False, colour, thick, cv2.LINE_AA)


#: Farthest ground distance drawn, m: beyond it a line is within a pixel or two of the horizon, and
#: a context's valid length may be anything finite (1e308 would be 2e308 sample points).
DRAW_FAR = 500.0


def _fit_pixels(cal: CameraCalibration, fit: Fit, length: float | None = None) -> np.ndarray:
    length = fit.valid_length if length is None else length
    return cal.fit_to_image(fit, step=0.5, length=min(length, DRAW_FAR))


def draw_overlay(bgr: np.ndarray, cal: CameraCalibration, det: Detection, predicted: list[Fit] | None = None,
                 title: str = "") -> np.ndarray:
    """A copy of the frame with the detection drawn on it (calibration-sized pixels)."""
    img = bgr.copy()
    sx, sy = img.shape[1] / cal.size[0], img.shape[0] / cal.size[1]
    scale = np.array([sx, sy])
    thick = max(1, round(img.shape[1] / 400))
    for c in det.curves:
        _poly(img, c * scale, CURVE, 1)
    for r in det.rejected:
        colour = STAGE_COLOURS.get(r.stage, (128, 128, 128))
        if r.fit is not None:
            _poly(img, _fit_pixels(cal, r.fit) * scale, colour, thick)
        else:
            _poly(img, r.pixels * scale, colour, thick)
    for q in predicted or []:
        ij = _fit_pixels(cal, q, length=max(q.valid_length, 30.0)) * scale
        for k in range(0, len(ij) - 1, 2):
            _poly(img, ij[k:k + 2], PREDICTED, thick)
    if len(det.points):
        for i, j in np.round(det.points * scale).astype(int):
            cv2.circle(img, (int(i), int(j)), thick + 1, POINTS, -1)
    for f in sorted(det.fits, key=lambda f: f.strength):
        ij = _fit_pixels(cal, f) * scale
        strong = f.strength >= 0.3  # weak fits thin and unlabelled, so the picture stays readable
        _poly(img, ij, KEPT if strong else WEAK, thick + 2 if strong else thick)
        if len(ij) and strong:
            far = ij[np.argmin(ij[:, 1])]
            cv2.putText(img, f"{f.strength:.2f}", (int(far[0]) + 3, int(far[1])), cv2.FONT_HERSHEY_SIMPLEX,
                        0.4 * thick, KEPT, thick, cv2.LINE_AA)
    _legend(img, det, title, thick)
    return img


def _legend(img: np.ndarray, det: Detection, title: str, thick: int) -> None:
    rows = [(title, (255, 255, 255))] if title else []
    n_strong = sum(f.strength >= 0.3 for f in det.fits)
    rows += [("curves", CURVE), (f"kept {n_strong} (+{len(det.fits) - n_strong} below 0.3, thin)", KEPT),
             ("predicted", PREDICTED)]
    rows += [(f"{stage} {n}", STAGE_COLOURS.get(stage, (128, 128, 128))) for stage, n in det.counts().items()]
    fs = 0.35 * thick
    for k, (text, colour) in enumerate(rows):
        y = int((k + 1) * 14 * thick)
        cv2.putText(img, text, (6, y), cv2.FONT_HERSHEY_SIMPLEX, fs, (0, 0, 0), thick + 2, cv2.LINE_AA)
        cv2.putText(img, text, (6, y), cv2.FONT_HERSHEY_SIMPLEX, fs, colour, thick, cv2.LINE_AA)
