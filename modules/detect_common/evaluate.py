"""Accuracy of detected fits against true lines (the issue's acceptance measures).

Lateral error is the x difference between a detected fit and the nearest true line, sampled
every metre over 5-20 m ahead where the detection is valid. A detection more than
`false_distance` from every true line there is a false line.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from modules.lanegeom import Fit


@dataclass(frozen=True, slots=True)
class Match:
    truth_index: int
    rms: float  # m over the compared stretch
    errors: np.ndarray  # m, signed, per sampled y


def lateral_errors(fit: Fit, truth: Fit, near: float = 5.0, far: float = 20.0, step: float = 1.0) -> np.ndarray:
    """Signed x differences (m) at y in [near, far] within the detection's measured range."""
    y0 = max(near, fit.start)
    y1 = min(far, fit.valid_length)
    if y1 < y0:
        return np.zeros(0)
    y = np.arange(y0, y1 + 1e-9, step)
    return np.asarray(fit.x_at(y) - truth.x_at(y), dtype=float)


def best_match(fit: Fit, truths: list[Fit], near: float = 5.0, far: float = 20.0) -> Match | None:
    """The true line the fit lies closest to (rms), or None when the stretches do not overlap."""
    best: Match | None = None
    for k, t in enumerate(truths):
        e = lateral_errors(fit, t, near, far)
        if e.size == 0:
            continue
        rms = float(np.sqrt(np.mean(e**2)))
        if best is None or rms < best.rms:
            best = Match(k, rms, e)
    return best


@dataclass(slots=True)
class Accuracy:
    """Accumulated over frames: per-sample absolute errors of true detections, false lines."""

    false_distance: float = 0.5
    errors: list[float] = field(default_factory=list)
    false_lines: int = 0
    frames: int = 0
    confidences: list[float] = field(default_factory=list)
    false_confidences: list[float] = field(default_factory=list)
    found: dict[int, int] = field(default_factory=dict)  # truth index -> frames it was found

    def add(self, fits: list[Fit], truths: list[Fit], near: float = 5.0, far: float = 20.0) -> None:
        self.frames += 1
        seen = set()
        for f in fits:
            self.confidences.append(f.strength)
            m = best_match(f, truths, near, far)
            if m is None:
                continue
            if float(np.abs(m.errors).max()) > self.false_distance:
                self.false_lines += 1
                self.false_confidences.append(f.strength)
                continue
            self.errors += list(np.abs(m.errors))
            seen.add(m.truth_index)
        for k in seen:
            self.found[k] = self.found.get(k, 0) + 1

    def summary(self) -> dict[str, float]:
        e = np.asarray(self.errors)
        c = np.asarray(self.confidences)
        return {
            "frames": self.frames,
            "median_m": float(np.median(e)) if e.size else float("nan"),
            "p95_m": float(np.percentile(e, 95)) if e.size else float("nan"),
            "false_per_frame": self.false_lines / max(self.frames, 1),
            "confidence_p50": float(np.median(c)) if c.size else 0.0,
            "confidence_p90": float(np.percentile(c, 90)) if c.size else 0.0,
            "confidence_max": float(c.max()) if c.size else 0.0,
            "false_confidence_p90": float(np.percentile(self.false_confidences, 90)) if self.false_confidences else 0.0,
            "false_confidence_max": max(self.false_confidences, default=0.0),
        }


def found_lines(fits: list[Fit], truths: list[Fit], tolerance: float = 0.3, min_overlap: float = 3.0) -> list[bool]:
    """For each true line: is there a fit within `tolerance` rms of it over >= `min_overlap` m?"""
    out = []
    for t in truths:
        ok = False
        for f in fits:
            e = lateral_errors(f, t, 5.0, 30.0)
            if e.size >= min_overlap and float(np.sqrt(np.mean(e**2))) <= tolerance:
                ok = True
                break
        out.append(ok)
    return out
