"""1-D edge detection along scanlines and the painted-line shape test (thesis 6.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class RowEdges:
    """Edges found on the rake's rows: working-image (i, j) and gradient sign per edge, plus
    the centres of paint-shaped pairs."""

    edges: np.ndarray  # (n, 2) float (i, j)
    polarity: np.ndarray  # (n,) +1 rising (dark to bright, left to right), -1 falling
    paint: np.ndarray  # (m, 2) float (i, j) centres of bright stripes of paint width


def row_edges(img: np.ndarray, rows: np.ndarray, threshold: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(row index, column, signed gradient) of gradient-magnitude peaks along each row.

    Column positions are sub-pixel (parabola through the peak and its neighbours).
    """
    prof = img[rows].astype(np.float32)
    grad = np.zeros_like(prof)
    grad[:, 1:-1] = 0.5 * (prof[:, 2:] - prof[:, :-2])
    mag = np.abs(grad)
    peak = np.zeros_like(mag, dtype=bool)
    peak[:, 1:-1] = (mag[:, 1:-1] >= mag[:, :-2]) & (mag[:, 1:-1] > mag[:, 2:]) & (mag[:, 1:-1] >= threshold)
    r, c = np.nonzero(peak)
    left, mid, right = mag[r, c - 1], mag[r, c], mag[r, c + 1]
    den = left - 2 * mid + right
    off = np.where(np.abs(den) > 1e-6, 0.5 * (left - right) / np.where(np.abs(den) > 1e-6, den, 1.0), 0.0)
    return r, c + np.clip(off, -0.5, 0.5), grad[r, c]


def paint_pairs(r: np.ndarray, col: np.ndarray, g: np.ndarray, min_px: np.ndarray, max_px: np.ndarray) -> np.ndarray:
    """Shape test: a rising edge followed on the same row by a falling edge min..max px later
    (a bright stripe of paint width). Returns (k, 2) of (row index, centre column).

    `min_px` and `max_px` are per row index (paint width in pixels shrinks with distance).
    """
    if r.size < 2:
        return np.zeros((0, 2))
    same = r[1:] == r[:-1]
    rise_fall = (g[:-1] > 0) & (g[1:] < 0)
    width = col[1:] - col[:-1]
    rr = r[:-1]
    ok = same & rise_fall & (width >= min_px[rr]) & (width <= max_px[rr])
    return np.column_stack([rr[ok], 0.5 * (col[:-1][ok] + col[1:][ok])])
