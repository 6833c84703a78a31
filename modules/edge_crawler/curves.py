"""Curve extraction, the stand-in for NI's Extract Curves (thesis 7.1).

Canny edges traced with `cv2.findContours`; each curve carries its pixel list (ordered along
the trace), its mean edge strength (Sobel magnitude on the same plane, 0..1) and a closed flag.
With RETR_CCOMP a one-pixel-wide closed loop is an outer contour with a hole, so "has a child"
is the closed test; holes themselves are skipped. An open curve's outer contour runs out and
back over the same pixels, so the first visit of each pixel gives the curve once, in order.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

SOBEL_L1_MAX = 2040.0  # |gx| + |gy| of a 3x3 Sobel on 8-bit input


@dataclass(frozen=True, slots=True)
class Curve:
    pixels: np.ndarray  # (n, 2) working-image (i, j), ordered along the curve
    strength: float  # mean edge strength, 0..1
    closed: bool
    plane: str


def extract_curves(img: np.ndarray, plane: str, canny_low: float, canny_high: float,
                   strength_norm: float) -> list[Curve]:
    """All curves of one preprocessed 8-bit plane."""
    edges = cv2.Canny(img, canny_low, canny_high, L2gradient=False)
    gx = cv2.Sobel(img, cv2.CV_16S, 1, 0)
    gy = cv2.Sobel(img, cv2.CV_16S, 0, 1)
    mag = (np.abs(gx.astype(np.int32)) + np.abs(gy.astype(np.int32))).astype(np.float32)
    contours, hierarchy = cv2.findContours(edges, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if hierarchy is None:
        return []
    hier = hierarchy[0]
    w = img.shape[1]
    scale = 1.0 / min(strength_norm, SOBEL_L1_MAX)
    out = []
    for cnt, (_, _, child, parent) in zip(contours, hier, strict=True):
        if parent != -1:
            continue  # a hole: the inside of a closed curve already counted
        pts = cnt[:, 0, :]
        closed = child != -1
        if not closed:
            key = pts[:, 1] * w + pts[:, 0]
            _, first = np.unique(key, return_index=True)
            pts = pts[np.sort(first)]
        strength = float(mag[pts[:, 1], pts[:, 0]].mean()) * scale
        out.append(Curve(pixels=pts, strength=min(1.0, strength), closed=closed, plane=plane))
    return out
