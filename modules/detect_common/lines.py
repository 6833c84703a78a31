"""Line fits from ground points: RANSAC (Appendix A4) plus the shared confidence parts (thesis 6).

Rake Edge, Color Roadbed, Texture and Side Camera all end the same way: points in the local
frame go through RANSAC (seeded with the last lane result where the thesis says so) and each
fit's confidence comes from its point count and fit quality; `Consistency` then scales it by
how well it agrees with the previous frame's fits.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pydantic import Field

from modules.lanegeom import Fit
from modules.lanegeom.difference import fit_difference
from modules.lanegeom.ransac import RansacParams, ransac_fit
from topics.messages.lines import LineKind, LinePosition
from topics.runtime import FiniteParams


class RansacSettings(FiniteParams):
    """The A4 knobs the detectors expose."""

    order: int = Field(2, ge=1, le=2, description="fit order (the thesis uses 2nd order)")
    hypotheses: int = Field(100, ge=1, le=10_000, description="random hypotheses per fit (each is a row of the inlier matrix)")
    cutoff_near: float = Field(0.15, gt=0, description="m, inlier distance at 5 m")
    cutoff_far: float = Field(0.45, gt=0, description="m, inlier distance at 40 m")
    distinct: float = Field(0.25, gt=0, description="m^2, A1 difference between returned fits")
    min_points: int = Field(8, ge=3, description="fewer inliers: no fit")
    count_norm: float = Field(30.0, gt=0, description="inliers that give full count confidence")
    w_count: float = Field(0.5, ge=0, description="confidence weight of the inlier count")
    w_quality: float = Field(0.5, ge=0, description="confidence weight of the fit quality (rms vs cutoff)")
    max_a: float = Field(0.01, gt=0, description="1/m: fits curving more (|a|, radius 1/(2a) = 50 m) are not roads")
    max_b: float = Field(0.6, gt=0, description="fits more oblique than this slope dx/dy (at their points' median y) are dropped")

    def params(self, top_k: int) -> RansacParams:
        return RansacParams(order=self.order, n_hypotheses=self.hypotheses, cutoff_min=self.cutoff_near,
                            cutoff_max=self.cutoff_far, top_k=top_k, distinct=self.distinct)


@dataclass(frozen=True, slots=True)
class FoundLine:
    fit: Fit
    inlier_mask: np.ndarray


def ransac_lines(
    xy: np.ndarray,
    settings: RansacSettings,
    top_k: int,
    rng: np.random.Generator,
    seeds: list[Fit] | None = None,
    *,
    source: str,
    position: LinePosition = LinePosition.UNKNOWN,
    kind: LineKind | None = None,
) -> list[FoundLine]:
    """Up to `top_k` distinct fits through (n, 2) ground points, each with confidence (A4, 6.1)."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(xy) < settings.min_points:
        return []
    seed_arr = None if not seeds else np.array([s.coeffs for s in seeds])
    # Ask for spares: candidates too curved or oblique to be a road line are dropped below.
    found = ransac_fit(xy[:, 0], xy[:, 1], settings.params(top_k + 2), rng, seed_arr)
    out = []
    for cand in found:
        if len(out) >= top_k:
            break
        a_, b_, _ = cand.coeffs
        y_mid = float(np.median(xy[cand.inlier_mask, 1])) if cand.inliers else 0.0
        slope = 2.0 * a_ * y_mid + b_  # where the line was measured, not extrapolated to y = 0
        if cand.inliers < settings.min_points or abs(a_) > settings.max_a or abs(slope) > settings.max_b:
            continue
        y_in = xy[cand.inlier_mask, 1]
        rms = np.sqrt(cand.sse / max(cand.inliers, 1))
        quality = 1.0 - min(1.0, rms / settings.cutoff_near)
        count = min(1.0, cand.inliers / settings.count_norm)
        conf = float(np.clip(settings.w_count * count + settings.w_quality * quality, 0.0, 1.0))
        a, b, c = cand.coeffs
        fit = Fit(a=float(a), b=float(b), c=float(c), valid_length=float(y_in.max()), start=float(y_in.min()),
                  strength=conf, sources=frozenset({source}), position=position, kind=kind)
        out.append(FoundLine(fit, cand.inlier_mask))
    return out


class Consistency:
    """Confidence over time (thesis 6.1-6.4: 'reduces the confidence on lines which are not
    consistent over time'). A fit keeps `1 - weight` of its confidence for nothing and earns the
    rest by lying within `scale` (rms, m) of one of the previous frame's fits.

    Stateful but pure: the caller passes each frame's fits in order (no clock).
    """

    def __init__(self, weight: float = 0.3, scale: float = 0.5, far: float = 20.0) -> None:
        self.weight, self.scale, self.far = weight, scale, far
        self.previous: list[Fit] = []

    def apply(self, fits: list[Fit]) -> list[Fit]:
        prev = self.previous
        out = []
        for f in fits:
            if prev:
                d = min(float(fit_difference(f.coeffs, p.coeffs, max(f.start, 2.0), self.far)) for p in prev)
                agree = float(np.exp(-d / self.scale**2))
            else:
                agree = 0.0
            out.append(replace(f, strength=f.strength * ((1.0 - self.weight) + self.weight * agree)))
        self.previous = list(fits)
        return out

    def reset(self) -> None:
        self.previous = []


def side_of(fit: Fit, y: float = 5.0) -> LinePosition:
    """LEFT or RIGHT of the vehicle by the fit's x at `y` ahead."""
    return LinePosition.LEFT if float(fit.x_at(y)) < 0 else LinePosition.RIGHT


def side_seeds(seeds: list[Fit], left: bool, y: float = 5.0) -> list[Fit]:
    """The seeds on one side of the vehicle."""
    return [s for s in seeds if (float(s.x_at(y)) < 0) == left]
