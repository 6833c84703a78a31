"""Per-scan features (thesis 6.5): normalised edges and flat regions of the range and height
profiles, curb steps, reflectivity peaks, and the grazing-angle test for false intensities.

All arrays are per beam, in beam order (right to left across the road for a forward scanner).
"""

from __future__ import annotations

import numpy as np


def local_median(v: np.ndarray, half: int) -> np.ndarray:
    """Running median of `v` over 2*half+1 beams (NaNs ignored; edges padded)."""
    pad = np.pad(v, half, mode="edge")
    win = np.lib.stride_tricks.sliding_window_view(pad, 2 * half + 1)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmedian(win, axis=1)


def normalised_range_edges(r: np.ndarray) -> np.ndarray:
    """|r[i+1] - r[i-1]| / r[i]: range edges made independent of the distance."""
    out = np.zeros_like(r)
    with np.errstate(all="ignore"):
        out[1:-1] = np.abs(r[2:] - r[:-2]) / r[1:-1]
    return np.nan_to_num(out, nan=0.0)


def flat(z: np.ndarray, half: int, tol: float) -> np.ndarray:
    """Beams whose neighbourhood's height spread (max - min) is under `tol` m: flat ground."""
    pad = np.pad(z, half, mode="edge")
    win = np.lib.stride_tricks.sliding_window_view(pad, 2 * half + 1)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            spread = np.nanmax(win, axis=1) - np.nanmin(win, axis=1)
    return np.nan_to_num(spread, nan=np.inf) < tol


def curb_steps(xyz: np.ndarray, half: int, min_h: float, max_h: float, flat_tol: float,
               range_edges: np.ndarray, min_range_edge: float, road_tol: float = 0.1) -> np.ndarray:
    """Indices of beams at a curb: a height step of min_h..max_h between flat ground on each
    side within `half` beams, where the normalised range edge also fires and the lower side is
    the road (within `road_tol` of the ground plane z = 0; a step up from a raised shoulder to a
    barrier is not a curb). The returned beam is the one on the lower (road) side."""
    z = xyz[:, 2]
    n = z.size
    is_flat = flat(z, max(1, half // 2), flat_tol)
    out = []
    i = half
    while i < n - half:
        lo, hi = z[i - half], z[i + half]
        step = hi - lo
        seg = z[i - half: i + half + 1]
        # Anything taller inside the step's neighbourhood (a barrier, a car) is no curb.
        tall = np.isfinite(seg).all() and float(np.ptp(seg)) > max_h + flat_tol
        if (np.isfinite(step) and min_h <= abs(step) <= max_h and not tall and abs(min(lo, hi)) <= road_tol and is_flat[i - half] and is_flat[i + half]
                and range_edges[i - half: i + half + 1].max() >= min_range_edge):
            # The road side is the lower one; take its beam nearest the step.
            low_side = seg < min(lo, hi) + flat_tol
            idx = np.flatnonzero(low_side)
            j = i - half + (idx.max() if step > 0 else idx.min())
            out.append(j)
            i += 2 * half  # one detection per step
        else:
            i += 1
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
