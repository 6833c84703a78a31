"""Moving fits and points with a change of vehicle pose (thesis 8.2.2 Line Maintenance, 9.2).

A `PoseChange` is where the vehicle is now, expressed in the local frame it had before:
`dx` right, `dy` forward (m), `dheading` clockwise (rad). Points seen in the old frame are
re-expressed in the new frame; fits are sampled, moved, refitted and their valid length is
reduced by the distance travelled.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from modules.lanegeom.fit import DEFAULT_STEP, Fit, polyfit_xy, sample_points

MIN_SAMPLE_LENGTH = 2.0  # m; a fit is sampled at least this far so the refit stays well posed
MAX_SAMPLES = 1000  # points per refit, whatever the distance moved (a 2nd-order refit needs 3)


@dataclass(frozen=True, slots=True)
class PoseChange:
    """The new vehicle pose in the old local frame (Appendix C conventions)."""

    dx: float = 0.0
    dy: float = 0.0
    dheading: float = 0.0  # rad, clockwise positive

    @property
    def distance(self) -> float:
        """Straight-line distance travelled, m."""
        return float(np.hypot(self.dx, self.dy))

    def inverse(self) -> PoseChange:
        """The change that brings the vehicle back: the old pose in the new frame."""
        back = apply_to_points(self, np.zeros((1, 2)))[0]
        return PoseChange(dx=float(back[0]), dy=float(back[1]), dheading=-self.dheading)

    def then(self, other: PoseChange) -> PoseChange:
        """This change followed by `other` (`other` is expressed in the frame this one ends in)."""
        c, s = np.cos(self.dheading), np.sin(self.dheading)
        # `other`'s offset is in the intermediate frame; turn it back into this change's frame.
        dx = self.dx + c * other.dx + s * other.dy
        dy = self.dy - s * other.dx + c * other.dy
        return PoseChange(dx=float(dx), dy=float(dy), dheading=self.dheading + other.dheading)


def apply_to_points(change: PoseChange, points: np.ndarray) -> np.ndarray:
    """`(n, 2)` points `(x, y)` in the old local frame, re-expressed in the new one."""
    pts = np.asarray(points, dtype=float)
    rel = pts - np.array([change.dx, change.dy])
    # The new +y axis is the old one turned clockwise by dheading; rotate points the other way.
    c, s = np.cos(change.dheading), np.sin(change.dheading)
    x = c * rel[..., 0] - s * rel[..., 1]
    y = s * rel[..., 0] + c * rel[..., 1]
    return np.stack([x, y], axis=-1)


def apply_to_fit(
    change: PoseChange,
    fit: Fit,
    step: float = DEFAULT_STEP / 2,
    order: int = 2,
    reduce_length: bool = True,
) -> Fit:
    """`fit` moved into the new frame: sample to its valid length, move, refit (8.2.2).

    The valid length drops by the distance travelled (not below 0) when `reduce_length`.
    Raises ValueError for a pose change that is not finite (a NaN from a lost pose estimate).
    """
    if not np.all(np.isfinite([change.dx, change.dy, change.dheading])):
        raise ValueError(f"pose change must be finite, got {change!r}")
    # Sample past both ends by the distance moved, so the refit covers the same stretch of road
    # in the new frame (start - d .. length - d) without extrapolating.
    margin = change.distance
    length = max(fit.valid_length, fit.start + MIN_SAMPLE_LENGTH)
    y0, y1 = fit.start - margin, length + margin
    # Cap the sample count so a huge change (a pose jump) costs no more than a normal one; the
    # points then spread out, which leaves a translation exact and a 2nd-order refit well posed.
    step = max(step, (y1 - y0) / (MAX_SAMPLES - 1))
    pts = apply_to_points(change, sample_points(fit.coeffs, y1, step, y0=y0))
    moved = fit.with_coeffs(polyfit_xy(pts[:, 0], pts[:, 1], order))
    if not reduce_length:
        return moved
    return replace(moved, valid_length=max(0.0, fit.valid_length - change.distance))
