"""Per-scan features (thesis 6.5): normalised edges and flat regions of the range and height
profiles, curb steps, reflectivity peaks, and the grazing-angle test for false intensities.

All arrays are per beam, in beam order (right to left across the road for a forward scanner).
"""

from __future__ import annotations

import numpy as np


def local_median(v: np.ndarray, half: int) -> np.ndarray:
    """Running median of `v` over 2*half+1 beams (edges padded; `v` has no NaNs)."""
    pad = np.pad(np.asarray(v, dtype=float), half, mode="edge")
    return np.median(np.lib.stride_tricks.sliding_window_view(pad, 2 * half + 1), axis=1)


def normalised_range_edges(r: np.ndarray) -> np.ndarray:
    """|r[i+1] - r[i-1]| / r[i]: range edges made independent of the distance."""
    out = np.zeros_like(r)
    with np.errstate(all="ignore"):
        out[1:-1] = np.abs(r[2:] - r[:-2]) / r[1:-1]
    return np.nan_to_num(out, nan=0.0)


def flat(z: np.ndarray, half: int, tol: float) -> np.ndarray:
    """Beams whose neighbourhood's height spread (max - min) is under `tol` m: flat ground.
    A missing beam (NaN) makes its neighbourhood not flat."""
    hi = np.pad(np.where(np.isnan(z), np.inf, z), half, mode="edge")
    lo = np.pad(np.where(np.isnan(z), -np.inf, z), half, mode="edge")
    w = 2 * half + 1
    spread = (np.lib.stride_tricks.sliding_window_view(hi, w).max(axis=1)
              - np.lib.stride_tricks.sliding_window_view(lo, w).min(axis=1))
    return spread < tol


def curb_steps(xyz: np.ndarray, half: int, min_h: float, max_h: float, flat_tol: float,
               range_edges: np.ndarray, min_range_edge: float, road_tol: float = 0.1) -> np.ndarray:
    """Indices of beams at a curb: a height step of min_h..max_h between flat ground on each
    side within `half` beams, where the normalised range edge also fires and the lower side is
    the road (within `road_tol` of the ground plane z = 0; a step up from a raised shoulder to a
    barrier is not a curb). The returned beam is the one on the lower (road) side."""
    z = xyz[:, 2]
    n = z.size
    is_flat = flat(z, max(1, half // 2), flat_tol)
    if n <= 2 * half:
        return np.zeros(0, dtype=int)
    # Vectorised pre-test of every beam; the few candidates are then walked in order.
    idx = np.arange(half, n - half)
    lo, hi = z[idx - half], z[idx + half]
    step = hi - lo
    win = np.lib.stride_tricks.sliding_window_view(z, 2 * half + 1)
    with np.errstate(invalid="ignore"):
        spread = win.max(axis=1) - win.min(axis=1)  # NaN where a beam is missing
        edge = np.lib.stride_tricks.sliding_window_view(range_edges, 2 * half + 1).max(axis=1)
        cand = (np.isfinite(step) & (np.abs(step) >= min_h) & (np.abs(step) <= max_h)
                & ~(spread > max_h + flat_tol)  # something taller nearby: a barrier, a car
                & (np.abs(np.minimum(lo, hi)) <= road_tol) & is_flat[idx - half] & is_flat[idx + half]
                & (edge >= min_range_edge))
    out = []
    last = -10**9
    for i in idx[cand]:
        if i < last + 2 * half:
            continue  # one detection per step
        seg = z[i - half: i + half + 1]
        low = np.flatnonzero(seg < min(z[i - half], z[i + half]) + flat_tol)
        out.append(i - half + (low.max() if z[i + half] > z[i - half] else low.min()))
        last = i
    return np.array(out, dtype=int)


def reflectivity_peaks(refl: np.ndarray, xyz: np.ndarray, half: int, min_ratio: float,
                       min_width: float, max_width: float, is_flat: np.ndarray) -> np.ndarray:
    """Centre beams of bright stripes: reflectivity over `min_ratio` times the local median,
    on flat ground, between min_width and max_width m wide."""
    r = refl.astype(float)
    base = local_median(r, half)
    bright = (r >= min_ratio * np.maximum(base, 1.0)) & is_flat
    out = []
    n = r.size
    i = 0
    while i < n:
        if not bright[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and bright[j + 1]:
            j += 1
        width = float(np.hypot(*(xyz[j, :2] - xyz[i, :2])))
        if min_width <= width + 0.5 * _beam_gap(xyz, i, j) <= max_width:
            out.append((i + j) // 2)
        i = j + 1
    return np.array(out, dtype=int)


def _beam_gap(xyz: np.ndarray, i: int, j: int) -> float:
    """Spacing of neighbouring beams at this stretch (a one-beam stripe still has a width)."""
    k = min(j + 1, len(xyz) - 1)
    g = float(np.hypot(*(xyz[k, :2] - xyz[j, :2]))) if k != j else 0.0
    return g if np.isfinite(g) else 0.0


def grazing_angle(xyz: np.ndarray, sensor: np.ndarray) -> np.ndarray:
    """Angle (deg) between each beam and the ground plane at its hit point."""
    d = xyz - sensor[None, :]
    n = np.linalg.norm(d, axis=1)
    with np.errstate(all="ignore"):
        return np.degrees(np.arcsin(np.clip(-d[:, 2] / n, -1.0, 1.0)))
