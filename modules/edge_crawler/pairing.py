"""Stripe pairing: the two edges of a painted stripe become lines at its centre.

Our addition to the curve fit filtering of thesis 7.2.3. Extract Curves (our Canny + contour
tracing) finds both edges of a painted stripe, half a paint width either side of where the line
is; a thin closed outline already becomes its centre line (7.2.1, `thin_centreline`), and this
does the same for open curves: two fits that run near-parallel a paint width apart, the left one
getting brighter towards the right and the right one darker (a bright band between them: white
or yellow paint, a curb's concrete top), each move half their separation towards the other.
Two edges with a dark gap between them (a painted line beside a curb) are not a stripe and stay
where they are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from modules.detect_common.ground import take_pixels
from modules.edge_crawler.arrays import prepend


@dataclass(frozen=True, slots=True)
class Sampled:
    """Fits sampled on a common grid of distances ahead: x (n, m), where each is valid (n, m)."""

    y: np.ndarray
    x: np.ndarray
    valid: np.ndarray

    @property
    def step(self) -> float:
        """m between samples (1 when there is a single one)."""
        return float(self.y[1] - self.y[0]) if len(self.y) > 1 else 1.0


def separation(d: np.ndarray, both: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Over the last axis, where `both`: (sample count, mean, peak-to-peak spread) of the
    separations `d` of two sampled lines."""
    cnt = both.sum(-1)
    mean = np.where(both, d, 0.0).sum(-1) / np.maximum(cnt, 1)
    spread = np.where(both, d, -np.inf).max(-1) - np.where(both, d, np.inf).min(-1)
    return cnt, mean, spread


def sample_fits(coeffs: np.ndarray, start: np.ndarray, far: np.ndarray, step: float, top: float) -> Sampled:
    """x = a*y^2 + b*y + c of each fit every `step` m from the nearest start out to the
    farthest end (at most `top`), valid within its own start..far."""
    lo = step * np.floor(float(start.min()) / step) if len(start) else 0.0
    y = np.arange(lo, max(lo, min(top, float(far.max()) if len(far) else lo)) + 1e-9, step)
    x = coeffs[:, :1] * y * y + coeffs[:, 1:2] * y + coeffs[:, 2:3]
    return Sampled(y, x, (y >= start[:, None]) & (y <= far[:, None]))


def parallel_pairs(s: Sampled, min_gap: float, max_gap: float, tol: float, min_overlap: float,
                   window: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every ordered pair (i left of j) of fits that overlap by `min_overlap` m along y, whose
    separation x_j - x_i over the nearest `window` m of their overlap stays within `tol` m
    (peak to peak) and averages min_gap..max_gap: (i, j, mean separation, spread), sorted by
    spread (the most parallel first). Only the near part counts: farther out a pixel spans
    more road than the paint is wide, so a stripe's two traced edges drift apart."""
    n = len(s.x)
    none = np.zeros(0, int), np.zeros(0, int), np.zeros(0), np.zeros(0)
    if n < 2:
        return none
    # Candidates first from each pair's overlap and its separation midway along it (n^2
    # scalars), so the sampled comparison below runs for a few pairs, not all n^2.
    rows = np.arange(n)
    lo = np.where(s.valid.any(axis=1), np.argmax(s.valid, axis=1), len(s.y))
    hi = len(s.y) - 1 - np.argmax(s.valid[:, ::-1], axis=1)
    start, end = np.maximum(lo[:, None], lo[None, :]), np.minimum(hi[:, None], hi[None, :])
    step = s.step
    near_end = np.minimum(end, start + int(round(window / step)))
    mid = np.clip((start + near_end) // 2, 0, len(s.y) - 1)
    d_mid = s.x[rows[None, :], mid] - s.x[rows[:, None], mid]
    i, j = np.nonzero(((end - start) * step >= min_overlap) & (d_mid >= min_gap - tol) & (d_mid <= max_gap + tol))
    if not len(i):
        return none
    cols = np.arange(len(s.y))[None, :]
    both = s.valid[i] & s.valid[j] & (cols <= near_end[i, j][:, None])
    _cnt, mean, spread = separation(s.x[j] - s.x[i], both)
    ok = (mean >= min_gap) & (mean <= max_gap) & (spread <= tol)
    i, j, mean, spread = i[ok], j[ok], mean[ok], spread[ok]
    order = np.argsort(spread, kind="stable")
    return i[order], j[order], mean[order], spread[order]


def nearest_partner_shift(n: int, i: np.ndarray, j: np.ndarray, gap: np.ndarray) -> np.ndarray:
    """Per fit, half the separation to its nearest partner (i left of j by `gap`): + for a
    left edge, - for a right one, 0 without a partner."""
    out = np.zeros(n)
    if not len(i):
        return out
    fit = np.concatenate([i, j])
    half = np.concatenate([gap, -gap]) * 0.5
    order = np.lexsort((np.abs(half), fit))  # by fit, nearest partner first
    fit, half = fit[order], half[order]
    first = prepend(True, fit[1:] != fit[:-1])
    out[fit[first]] = half[first]
    return out


def ground_x_direction(xy: np.ndarray) -> np.ndarray:
    """(h, w, 2) unit (di, dj) per working pixel: the image direction in which the ground's x
    (to the right of the vehicle) grows, from the (h, w, 2) ground table (0 above the horizon)."""
    gj, gi = np.gradient(xy[..., 0])  # d(ground x) / d(row), / d(column)
    n = np.hypot(gi, gj)
    return np.nan_to_num(np.stack([gi, gj], -1) / np.where(n > 0, n, 1.0)[..., None])


def rising(segments: list[np.ndarray], plane: list[int], xdir: np.ndarray,
           grads: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Per segment of (i, j) pixels, the mean image gradient (Sobel gx, gy of `grads[plane]`)
    along the ground's +x across it: > 0 where the image gets brighter to the right (the left
    edge of a bright stripe), < 0 at its right edge, about 0 inside it."""
    if not segments:
        return np.zeros(0)
    lens = [len(sg) for sg in segments]
    pix = np.vstack(segments)
    ids = np.repeat(np.arange(len(lens)), lens)
    of = np.repeat(plane, lens)
    u = take_pixels(xdir, pix)
    along = np.zeros(len(pix))
    for k, (gx, gy) in enumerate(grads):
        m = of == k
        q = pix[m]
        along[m] = gx[q[:, 1], q[:, 0]] * u[m, 0] + gy[q[:, 1], q[:, 0]] * u[m, 1]
    return np.bincount(ids, along, len(lens)) / np.maximum(lens, 1)
