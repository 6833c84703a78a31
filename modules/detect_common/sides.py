"""Row-endpoint detectors' common ending (thesis 6.2, 6.3): endpoints -> ground -> filtered ->
one RANSAC fit per side, with confidence from the fit and consistency over time."""

from __future__ import annotations

import numpy as np

from modules.detect_common.endpoints import consistent_endpoints
from modules.detect_common.ground import ScaledView, in_range
from modules.detect_common.lines import Consistency, RansacSettings, ransac_lines
from modules.detect_common.result import Detection, Rejected
from modules.lanegeom import Fit
from topics.messages.lines import LineKind, LinePosition


def fit_sides(det: Detection, view: ScaledView, left_ij: np.ndarray, right_ij: np.ndarray, *,
              settings: RansacSettings, rng: np.random.Generator, consistency: Consistency, source: str,
              positions: tuple[LinePosition, LinePosition], kind: LineKind, far: float, half_width: float,
              window: int, max_jump: float) -> None:
    """Fill `det` with one fit per side from (n, 2) working-pixel endpoints ordered by row."""
    fits: list[Fit] = []
    pts = []
    for ij, pos in ((left_ij, positions[0]), (right_ij, positions[1])):
        if len(ij) == 0:
            continue
        xy = view.to_ground(ij)
        ok = in_range(xy, 0.0, far, half_width)
        xs = np.where(ok, xy[:, 0], np.nan)
        keep = consistent_endpoints(xs, window, max_jump)
        bad = ok & ~keep
        if bad.any():
            det.rejected.append(Rejected("endpoint", view.to_full(ij[bad])))
        pts.append(view.to_full(ij[keep]))
        found = ransac_lines(xy[keep], settings, 1, rng, source=source, position=pos, kind=kind)
        if not found and keep.any():
            det.rejected.append(Rejected("ransac", view.to_full(ij[keep])))
        fits += [f.fit for f in found]
    det.points = np.vstack(pts) if pts else np.zeros((0, 2))
    det.fits = consistency.apply(fits)
