"""Line fit merging, thesis Appendix A3, step by step as the appendix lists it.

`alpha` (0..1) is the weight of line 1: a merged point is `alpha*p1 + (1-alpha)*p2`, so
alpha = 1 keeps line 1 and the valid length rule `alpha*l1 + (1-alpha)*l2` agrees with it. (The
appendix's wording of step 3, "a fraction alpha of the distance from line 1 to line 2", would
make alpha the weight of line 2; we follow its definition of alpha as the weight of line 1.)
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from modules.lanegeom.fit import Fit, polyfit_xy, sample_points


@dataclass(frozen=True, slots=True)
class MergeParams:
    """Thresholds of A3 step 2 and the strength rule."""

    max_variance: float = 0.25  # m^2, variance of the closest-point distances
    max_mean_fraction: float = 0.5  # of the lane width, mean closest-point distance
    lane_width: float = 3.6  # m
    strength_fraction: float = 0.5  # share of the lesser strength added to the greater
    step: float = 0.5  # m between generated points


@dataclass(frozen=True, slots=True)
class MergeResult:
    """The merged fit, or None when step 2 aborted; with the step 2 statistics."""

    fit: Fit | None
    mean_distance: float
    variance: float
    points: np.ndarray  # the point array of step 6 (empty when aborted)

    @property
    def aborted(self) -> bool:
        return self.fit is None


def closest_point_distances(points1: np.ndarray, points2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each point of `points1`, the distance to and the index of its closest point in `points2`."""
    d = np.linalg.norm(points1[:, None, :] - points2[None, :, :], axis=-1)
    idx = np.argmin(d, axis=1)
    return d[np.arange(len(points1)), idx], idx


def merge_fits(
    line1: Fit, line2: Fit, alpha: float = 0.5, params: MergeParams | None = None, force: bool = False
) -> MergeResult:
    """Merge two fits (A3). Aborts (fit None) on a bad match unless `force`, and always when a
    fit or the step 2 statistics are not finite (no merge of a NaN fit is a usable line)."""
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must be within 0..1, got {alpha}")
    p = params or MergeParams()
    # Checked before sampling: a NaN length cannot be sampled, an infinite coefficient warns.
    if not np.all(np.isfinite([*line1.coeffs, line1.valid_length, *line2.coeffs, line2.valid_length])):
        return MergeResult(None, float("nan"), float("nan"), np.empty((0, 2)))
    # 1) points of both fits from 0 out to the shorter valid length b.
    b = min(line1.valid_length, line2.valid_length)
    pts1 = sample_points(line1.coeffs, b, p.step)
    pts2 = sample_points(line2.coeffs, b, p.step)
    # 2) closest-point pairs and their statistics; abort on a poor match unless forced.
    dist, idx = closest_point_distances(pts1, pts2)
    mean, var = float(dist.mean()), float(dist.var())
    # A3 step 2's abort, also for statistics that are not finite (huge fits overflow the
    # distances), which the comparisons alone would let through: `var > max_variance` is False for NaN.
    if not (np.isfinite(mean) and np.isfinite(var)) or (
        not force and (var > p.max_variance or mean > p.max_mean_fraction * p.lane_width)
    ):
        return MergeResult(None, mean, var, np.empty((0, 2)))
    # 3) a point between each pair, weighted alpha towards line 1.
    head = alpha * pts1 + (1.0 - alpha) * pts2[idx]
    # 4) the rest of the longer line, from b to its valid length.
    longer = line1 if line1.valid_length >= line2.valid_length else line2
    points = head
    if longer.valid_length > b:
        tail = sample_points(longer.coeffs, longer.valid_length, p.step, y0=b)
        # 5) shift it sideways so it starts where the merged head ends.
        tail[:, 0] -= tail[0, 0] - head[-1, 0]
        # 6) concatenate (the shared point at b once) and fit a 2nd-order line.
        points = np.vstack([head, tail[1:]])
    a_, b_, c_ = polyfit_xy(points[:, 0], points[:, 1], 2)
    strength = max(line1.strength, line2.strength) + p.strength_fraction * min(line1.strength, line2.strength)
    merged = replace(
        line1, a=float(a_), b=float(b_), c=float(c_), strength=strength,
        valid_length=alpha * line1.valid_length + (1.0 - alpha) * line2.valid_length,
        sources=line1.sources | line2.sources,
    )
    return MergeResult(merged, mean, var, points)
