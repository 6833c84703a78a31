"""Curve extraction, the stand-in for NI's Extract Curves (thesis 7.1).

Canny edges traced with `cv2.findContours`; each curve carries its pixel list (ordered along
the trace), its mean edge strength (Sobel magnitude on the same plane, 0..1) and a closed flag.
With RETR_CCOMP a one-pixel-wide closed loop is an outer contour with a hole, so "has a child"
is the closed test; holes themselves are skipped. An open curve's outer contour runs out and
back over the same pixels, so the first visit of each pixel gives the curve once, in order.
All contours are deduplicated and scored together (one `np.unique`, one `np.bincount`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from modules.edge_crawler.arrays import split_rows, take_rows

SOBEL_L1_MAX = 2040.0  # |gx| + |gy| of a 3x3 Sobel on 8-bit input


@dataclass(frozen=True, slots=True)
class Curve:
    pixels: np.ndarray  # (n, 2) working-image (i, j), ordered along the curve
    strength: float  # mean edge strength, 0..1
    closed: bool
    plane: str


def gradients(img: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """3x3 Sobel gx, gy and |gx| + |gy| (float32) of an 8-bit plane, as Canny computes them."""
    gx = cv2.Sobel(img, cv2.CV_32F, 1, 0)
    gy = cv2.Sobel(img, cv2.CV_32F, 0, 1)
    return gx, gy, np.abs(gx) + np.abs(gy)


def extract_curves(img: np.ndarray, plane: str, canny_low: float, canny_high: float, strength_norm: float,
                   grads: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> list[Curve]:
    """All curves of one preprocessed 8-bit plane (`grads`: its `gradients`, when at hand)."""
    edges = cv2.Canny(img, canny_low, canny_high, L2gradient=False)
    mag = (grads if grads is not None else gradients(img))[2]
    contours, hierarchy = cv2.findContours(edges, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if hierarchy is None:
        return []
    hier = hierarchy[0]
    outer = np.flatnonzero(hier[:, 3] == -1)  # holes: inside of a closed curve
    if not outer.size:
        return []
    h, w = img.shape
    pts_list = [contours[k][:, 0, :] for k in outer.tolist()]
    closed = hier[outer, 2] != -1
    lens = np.array([len(c) for c in pts_list])
    ids = np.repeat(np.arange(len(outer)), lens)
    pts = np.concatenate(pts_list)
    # First visit of each pixel of an open curve, all curves in one unique (closed ones keep all).
    key = ids.astype(np.int64) * (w * h) + pts[:, 1].astype(np.int64) * w + pts[:, 0]
    keep = np.ones(len(pts), bool)
    openpx = np.flatnonzero(~closed[ids])
    if openpx.size:
        keep[openpx] = False
        _, first = np.unique(key[openpx], return_index=True)
        keep[openpx[first]] = True
    sel = np.flatnonzero(keep)
    pts, ids = take_rows(pts, sel), ids[sel]  # (a boolean mask on the (n, 2) rows is slower)
    counts = np.bincount(ids, minlength=len(outer))
    strength = np.bincount(ids, mag[pts[:, 1], pts[:, 0]], len(outer)) / counts / min(strength_norm, SOBEL_L1_MAX)
    cuts = np.cumsum(counts)[:-1]
    return [Curve(c, min(1.0, st), cl, plane)
            for c, st, cl in zip(split_rows(pts, cuts), strength.tolist(), closed.tolist(), strict=True)]
