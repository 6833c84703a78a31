"""The Rake Edge Detector's core (thesis 6.1).

Two rakes of parallel horizontal scanlines cover the left and right of the image (split at the
vehicle's centre line as it projects into the image). Each scanline gets 1-D edge detection;
the shape test for painted lines adds the centre of every bright stripe of paint width. The
edge points of each side, in local coordinates, go through a 2nd-order RANSAC (Appendix A4)
with the last lane result as seeded candidates, and the top two distinct fits of each side are
reported. Confidence: inlier count and fit quality, then reduced for fits not consistent with
the previous frame's.
"""

from __future__ import annotations

import cv2
import numpy as np
from pydantic import Field

from modules.detect_common.context import predicted_fits
from modules.detect_common.frame import plane
from modules.detect_common.ground import ScaledView, in_range
from modules.detect_common.lines import Consistency, RansacSettings, ransac_lines, side_seeds
from modules.detect_common.result import Detection, Rejected
from modules.lanegeom import CameraCalibration, Fit
from modules.rake_edge.scan import paint_pairs, row_edges
from topics.messages.lines import LineKind, LinePosition, RoadContext
from topics.runtime import FiniteParams


class RakeEdgeParams(FiniteParams):
    model_config = {"extra": "forbid"}
    name: str = Field("rake_edge", description="detector name (LineFit.source)")
    plane: str = Field("gray", description="image plane: gray, blue, green or red")
    downsample: int = Field(2, ge=1, le=8, description="image size divisor before the rakes")
    blur: int = Field(3, ge=0, le=15, description="Gaussian low-pass before edge detection, px")
    rows: int = Field(40, ge=3, description="scanlines per rake")
    near: float = Field(5.0, gt=0, description="m: nearest scanline's ground distance")
    far: float = Field(35.0, gt=0, description="m: farthest scanline's ground distance")
    half_width: float = Field(8.0, gt=0, description="m: edge points farther to the side are ignored")
    edge_threshold: float = Field(15.0, gt=0, description="grey levels/px: minimum 1-D gradient of an edge")
    paint_min: float = Field(0.06, gt=0, description="m: narrowest painted line for the shape test")
    paint_max: float = Field(0.35, gt=0, description="m: widest painted line for the shape test")
    paint_copies: int = Field(2, ge=0, description="how many times each paint centre is added to the points")
    paint_kind: float = Field(0.3, ge=0, le=1, description="fraction of paint points among inliers for kind=paint")
    top_k: int = Field(2, ge=1, description="distinct fits per side (the thesis returns two)")
    seed_own: bool = Field(True, description="also seed RANSAC with this detector's last fits")
    ransac: RansacSettings = Field(default_factory=lambda: RansacSettings(distinct=1.0, max_a=0.03, max_b=1.0))
    consistency_weight: float = Field(0.3, ge=0, le=1, description="share of confidence earned by agreeing with the last frame")
    consistency_scale: float = Field(0.4, gt=0, description="m rms: agreement scale for consistency over time")
    seed: int = Field(0, ge=0, description="random seed of the RANSAC draws (reproducible runs)")


class RakeEdge:
    """Stateful (last fits, consistency, random stream) but pure: no clock, no I/O."""

    def __init__(self, params: RakeEdgeParams | None = None) -> None:
        self.p = params or RakeEdgeParams()
        self.rng = np.random.default_rng(self.p.seed)
        self.consistency = Consistency(self.p.consistency_weight, self.p.consistency_scale)
        self.last: list[Fit] = []
        self._geometry: tuple[object, tuple[int, int], np.ndarray, np.ndarray] | None = None

    def scan_rows(self, view: ScaledView, height: int) -> np.ndarray:
        """Working-image rows whose centre-line ground distance spans near..far evenly."""
        y = np.linspace(self.p.near, self.p.far, self.p.rows)
        ij = view.to_image(np.column_stack([np.zeros_like(y), y]))
        j = ij[:, 1]
        j = np.unique(np.round(j[np.isfinite(j)]).astype(int))
        return j[(j >= 1) & (j < height - 1)]

    def detect(self, bgr: np.ndarray, cal: CameraCalibration, ctx: RoadContext | None = None) -> Detection:
        p = self.p
        h0, w0 = bgr.shape[:2]
        # at least 8x8 working pixels, as color_roadbed: a tiny frame gives no lines, not a cv2 error
        small = cv2.resize(bgr, (max(8, w0 // p.downsample), max(8, h0 // p.downsample)),
                           interpolation=cv2.INTER_AREA)
        img = plane(small, p.plane)
        if p.blur >= 3:
            img = cv2.GaussianBlur(img, (p.blur | 1, p.blur | 1), 0)
        h, w = img.shape
        view = ScaledView.of(cal, cal.size, (w, h))
        rows, px_per_m = self._rows_and_scale(view, cal, (w, h))
        det = Detection()
        if rows.size == 0:
            return det
        ends = view.to_full(np.column_stack([np.tile([0.0, w - 1.0], rows.size), np.repeat(rows, 2)]))
        det.curves = list(ends.reshape(-1, 2, 2))
        r, col, g = row_edges(img, rows, p.edge_threshold)
        centres = paint_pairs(r, col, g, p.paint_min * px_per_m, p.paint_max * px_per_m)
        edge_ij = np.column_stack([col, rows[r]]).astype(float)
        paint_ij = np.column_stack([centres[:, 1], rows[centres[:, 0].astype(int)]]) if len(centres) else np.zeros((0, 2))
        ij = np.vstack([edge_ij] + [paint_ij] * p.paint_copies)
        is_paint = np.r_[np.zeros(len(edge_ij), bool), np.ones(len(paint_ij) * p.paint_copies, bool)]
        xy = view.to_ground(ij)
        ok = in_range(xy, 0.0, p.far * 1.5, p.half_width)
        xy, is_paint, ij = xy[ok], is_paint[ok], ij[ok]
        det.points = view.to_full(ij)
        seeds = predicted_fits(ctx) + (self.last if p.seed_own else [])
        fits: list[Fit] = []
        for left in (True, False):
            m = xy[:, 0] < 0 if left else xy[:, 0] >= 0
            pos = LinePosition.LEFT if left else LinePosition.RIGHT
            found = ransac_lines(xy[m], p.ransac, p.top_k, self.rng, side_seeds(seeds, left),
                                 source=p.name, position=pos, kind=LineKind.EDGE)
            if not found and m.sum():
                det.rejected.append(Rejected("ransac", view.to_full(ij[m])))
            for fl in found:
                paint_share = float(is_paint[m][fl.inlier_mask].mean())
                kind = LineKind.PAINT if paint_share >= p.paint_kind else LineKind.EDGE
                fits.append(_with_kind(fl.fit, kind))
        det.fits = self.consistency.apply(fits)
        self.last = fits
        return det

    def _rows_and_scale(self, view: ScaledView, cal: CameraCalibration,
                        size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """The rake rows and the working pixels per lateral metre on each, computed once per
        calibration and image size (they depend on nothing else)."""
        g = self._geometry
        if g is not None and g[0] is cal and g[1] == size:
            return g[2], g[3]
        rows = self.scan_rows(view, size[1])
        xy = view.to_ground(np.column_stack([np.full(rows.size, size[0] / 2.0), rows]))
        left = view.to_image(xy - [0.5, 0.0])
        right = view.to_image(xy + [0.5, 0.0])
        px = np.abs(right[:, 0] - left[:, 0])
        px = np.where(np.isfinite(px), px, 1.0)
        self._geometry = (cal, size, rows, px)
        return rows, px


def _with_kind(fit: Fit, kind: LineKind) -> Fit:
    from dataclasses import replace

    return replace(fit, kind=kind)
