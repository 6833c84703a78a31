"""What this frame's other lines and the context's lane width say about each Edge Crawler line.

Our addition to the confidence of thesis 7.3, from two things the thesis says. The Edge
Crawler's worst flaw is sidewalks and walls beside the road, "strong edges in a shape similar
and parallel to the lines of the actual road", for which the Road Tracker got "specific code to
reduce the strength of exterior parallel edge crawler lines" (11.1); and the Road Tracker tells
lane lines apart by the lane width (8). Here, over lines that run parallel (their separation
varies by at most `tol` m over at least `min_overlap` m):

- **exterior**: a line lies beyond a credible parallel line, on the side away from the vehicle,
  by more than one boundary's width (a painted edge line beside a curb is one boundary) and not
  by a whole number of lane widths (up to the context's lane count);
- **lane**: a credible parallel line lies a whole number of lane widths away, with no credible
  parallel line in between (a lane is empty from one line to the next).
"""

from __future__ import annotations

import numpy as np

from modules.edge_crawler.pairing import Sampled, separation


def parallel_offsets(s: Sampled, cols: np.ndarray, tol: float, min_overlap: float) -> tuple[np.ndarray, np.ndarray]:
    """(n, k) perpendicular offset of every line i from each line j of `cols` (m, signed like
    x: + = to the right), and (n, k) bool: i and j run parallel over enough common road."""
    both = s.valid[:, None, :] & s.valid[None, cols, :]
    cnt, mean, spread = separation(s.x[:, None, :] - s.x[None, cols, :], both)  # x_i - x_j
    par = ((cnt - 1) * s.step >= min_overlap) & (spread <= tol)
    par[cols, np.arange(len(cols))] = False
    # The separation along x is wider than the perpendicular one by 1/cos of j's heading.
    slope = np.gradient(s.x[cols], s.y, axis=1) if len(s.y) > 1 else np.zeros((len(cols), len(s.y)))
    mid = np.where(both, slope[None, :, :], 0.0).sum(-1) / np.maximum(cnt, 1)
    return mean / np.sqrt(1.0 + mid * mid), par


def vehicle_side(s: Sampled) -> np.ndarray:
    """Per line, +1 when it passes right of the vehicle, -1 left: the sign of where the tangent
    at its nearest valid point crosses y = 0."""
    first = np.argmax(s.valid, axis=1)
    rows = np.arange(len(s.x))
    slope = np.gradient(s.x, s.y, axis=1)[rows, first] if len(s.y) > 1 else np.zeros(len(s.x))
    return np.sign(s.x[rows, first] - slope * s.y[first])


def lane_multiple(gap: np.ndarray, lane_width: float, lanes: int, tol: float) -> np.ndarray:
    """|gap| within `tol` (share of a lane width) of k lane widths, k = 1..lanes."""
    k = np.clip(np.round(np.abs(gap) / lane_width), 1, max(lanes, 1))
    return np.abs(np.abs(gap) - k * lane_width) <= tol * lane_width


def support(s: Sampled, credible: np.ndarray, lane_width: float, lanes: int, tol: float, min_overlap: float,
            boundary: float, lane_tol: float) -> tuple[np.ndarray, np.ndarray]:
    """(exterior, lane) flags per line (see the module docstring)."""
    n = len(s.x)
    cols = np.flatnonzero(credible)  # only a credible line says something about another
    if n < 2 or not len(cols):
        return np.zeros(n, bool), np.zeros(n, bool)
    gap, par = parallel_offsets(s, cols, tol, min_overlap)
    side = vehicle_side(s)[cols]
    lane_gap = lane_multiple(gap, lane_width, lanes, lane_tol)
    beyond = np.abs(gap) > boundary
    exterior = (par & beyond & (np.sign(gap) == side[None, :]) & ~lane_gap).any(axis=1)
    lane = np.zeros(n, bool)
    for i, c in zip(*np.nonzero(par & beyond & lane_gap), strict=True):
        # Another credible line parallel to j strictly inside the lane from j to i?
        g = gap[cols, c] * np.sign(gap[i, c])
        between = par[cols, c] & (g > boundary) & (g < abs(gap[i, c]) - boundary)
        between[cols == i] = False
        if not between.any():
            lane[i] = True
    return exterior, lane
