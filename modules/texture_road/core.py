"""The Texture Road Detector's core (thesis 6.3).

The image is classified by a texture measure (local variance, see detect_common.texture for
why); horizontal lines are grown from the road seed upward from the bottom of the image, each
spreading left and right until it meets the texture boundary; growing stops at the first row
whose seed pixel is no longer road. Each row end is placed where the texture crosses halfway
from the road's level to the outside's, then moved out a little (texture_road.ends); the left
and right endpoints go to the local frame and through RANSAC: one 2nd-order fit per side, whose
confidence (RANSAC quality, stability over time) is lowered where the ends border paint or a
curb rather than rough ground.
"""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
from pydantic import Field

from modules.detect_common.frame import plane
from modules.detect_common.ground import ScaledView
from modules.detect_common.lines import Consistency, RansacSettings
from modules.detect_common.result import Detection
from modules.detect_common.seed import patch_points, seed_mask
from modules.detect_common.sides import fit_sides
from modules.detect_common.texture import local_variance, road_mask
from modules.detect_common.track import CentreTrack, TrackParams
from modules.lanegeom import CameraCalibration
from modules.texture_road.ends import (
    beyond_contrast,
    confidence_factor,
    measure_ends,
    outside_contrast,
    place_ends,
    weak_boundary_factor,
)
from topics.messages.lines import LineKind, LinePosition, RoadContext
from topics.runtime import FiniteParams


class TextureParams(FiniteParams):
    """Texture classification knobs shared with the Side Camera detector."""

    model_config = {"extra": "forbid"}
    plane: str = Field("gray", description="image plane classified")
    downsample: int = Field(4, ge=1, le=16, description="image size divisor (640x480 -> 160x120)")
    window: int = Field(7, ge=3, description="px: local-variance window")
    k_sigma: float = Field(2.0, ge=0, description="road if texture <= seed mean + k_sigma * seed std + margin")
    margin: float = Field(0.3, ge=0, description="log-variance margin over the seed statistics")
    row_band: int = Field(0, ge=0, description="rows each side pooled for per-row road statistics (0 = one threshold)")
    clean: int = Field(5, ge=0, description="px: morphological open/close of the road mask")
    seed_near: float = Field(5.0, gt=0, description="m: the road seed patch starts this far ahead")
    seed_far: float = Field(25.0, gt=0, description="m: and ends here (far road is rougher in the image)")
    seed_half_width: float = Field(1.0, gt=0, description="m: seed patch half width about the centreline")


class TextureRoadParams(TextureParams, TrackParams):
    name: str = Field("texture_road", description="detector name (LineFit.source)")
    far: float = Field(30.0, gt=0, description="m: rows farther than this are not grown")
    max_miss: int = Field(3, ge=0, description="rows whose seed pixel is not road that growth may step over")
    min_boundary: int = Field(6, ge=1, description="px of non-road beyond a row end for it to count as the boundary")
    half_width: float = Field(12.0, gt=0, description="m: endpoints farther to the side are dropped")
    # Tighter than TextureParams' 2 / 0.3 (kept for the Side Camera): on hal.sim those made the
    # whole image road (grass reads 1-2 log units rougher, the seed spread is 0.4-1.2).
    k_sigma: float = Field(1.0, ge=0, description="road if texture <= seed mean + k_sigma * seed std + margin")
    margin: float = Field(0.5, ge=0, description="log-variance margin over the seed statistics")
    refine: int = Field(3, ge=0, description="px: each row end is placed within this many px where the row's linear "
                        "texture crosses halfway from the road's level to the outside's (0 = the mask's end)")
    outset: float = Field(2.25, ge=0, description="px each row end then moves out: hal.sim's overgrown edges read rough "
                          "inside the visible pavement edge (see texture_road.ends)")
    contrast_full: float = Field(1.5, ge=0, description="log-texture contrast beyond a side's row ends up to which it "
                                 "keeps its full confidence (grass, brush: 1-2)")
    contrast_zero: float = Field(3.5, ge=0, description="contrast at which it keeps none (paint, curbs, barriers: 3-4); "
                                 "at most contrast_full = not used")
    weak_zero: float = Field(0.3, description="log-texture contrast half a window beyond a side's row ends at or "
                             "below which it keeps no confidence: hardly rougher than the road (cracks, surface changes)")
    weak_full: float = Field(0.8, description="contrast from which it keeps its full confidence (grass, brush: 1-3.4); "
                             "at most weak_zero = not used")
    endpoint_window: int = Field(7, ge=3, description="rows in the running median of endpoint filtering")
    endpoint_jump: float = Field(0.6, gt=0, description="m an endpoint may stray from that median")
    ransac: RansacSettings = Field(default_factory=lambda: RansacSettings(cutoff_near=0.25, cutoff_far=0.5,
                                                                          min_points=6, count_norm=25, max_a=0.03,
                                                                          max_b=1.5))
    consistency_weight: float = Field(0.3, ge=0, le=1, description="share of confidence earned by agreeing with the last frame")
    road_width: float = Field(7.2, gt=0, description="m: expected road width without a context (to centre on one edge)")
    seed: int = Field(0, ge=0, description="random seed of the RANSAC draws")


def classify_texture(bgr: np.ndarray, cal: CameraCalibration, p: TextureParams,
                     seed_xy: np.ndarray) -> tuple[np.ndarray, ScaledView, np.ndarray]:
    """(road mask of the working image, its view, the texture image (log local variance) it
    thresholded), the road seeded on the pixels of ground sample points `seed_xy` (n, 2)."""
    h0, w0 = bgr.shape[:2]
    small = cv2.resize(bgr, (max(8, w0 // p.downsample), max(8, h0 // p.downsample)), interpolation=cv2.INTER_AREA)
    tex = local_variance(plane(small, p.plane), p.window)
    h, w = tex.shape
    view = ScaledView.of(cal, cal.size, (w, h))
    seed = seed_mask(view, w, h, seed_xy)
    mask, _ = road_mask(tex, seed, p.k_sigma, p.margin, p.clean, p.row_band)
    return mask, view, tex


def seed_points(p: TextureParams, centre: np.ndarray, lateral: float = 0.0) -> np.ndarray:
    """Ground sample points of the seed patch about the centreline (shifted `lateral` m)."""
    return patch_points(p.seed_near, p.seed_far, p.seed_half_width, centre, lateral)


class TextureRoad:
    def __init__(self, params: TextureRoadParams | None = None) -> None:
        self.p = params or TextureRoadParams()
        self.rng = np.random.default_rng(self.p.seed)
        self.consistency = Consistency(self.p.consistency_weight, 0.5)
        self.track = CentreTrack.from_params(self.p)

    def detect(self, bgr: np.ndarray, cal: CameraCalibration, ctx: RoadContext | None = None) -> Detection:
        p = self.p
        width = ctx.lane_width * ctx.num_lanes if ctx is not None else p.road_width
        centre = self.track.centre(ctx, width)
        mask, view, tex = classify_texture(bgr, cal, p, seed_points(p, centre))
        h, w = mask.shape
        det = Detection()
        left, right, runs = [], [], []
        misses = 0
        # Rows from the bottom up; each starts at the centreline's column on that row.
        jj = np.arange(h - 1, -1, -1)
        ys = view.to_ground(np.column_stack([np.full(h, w / 2.0), jj]))[:, 1]
        ys_ok = np.nan_to_num(ys, nan=1e6)
        cols = view.to_image(np.column_stack([centre[0] * ys_ok**2 + centre[1] * ys_ok + centre[2], ys_ok]))[:, 0]
        for j, y, c0f in zip(jj, ys, cols, strict=True):
            if not np.isfinite(y) or y > p.far:
                break
            if y < 0:
                continue
            if not np.isfinite(c0f) or not 0 <= c0f < w:
                break
            c0 = int(c0f)
            row = mask[j]
            if not row[c0]:
                misses += 1
                if misses > p.max_miss:
                    break  # the seed column left the road for good: the far boundary
                continue
            misses = 0
            off = np.flatnonzero(~row)
            lo = off[off < c0]
            hi = off[off > c0]
            a = int(lo.max()) + 1 if lo.size else 0
            b = int(hi.min()) - 1 if hi.size else w - 1
            runs.append((a, j, b, j))
            # A boundary is rough ground beyond the end, not a small hole in the road.
            if a > 0 and not row[max(0, a - p.min_boundary): a].any():
                left.append((a - 0.5, j, a, b))
            if b < w - 1 and not row[b + 1: b + 1 + p.min_boundary].any():
                right.append((b + 0.5, j, a, b))
        if runs:  # each grown row, for the overlay (one conversion for all)
            det.curves = list(view.to_full(np.array(runs, float).reshape(-1, 2)).reshape(-1, 2, 2))
        sides = {LinePosition.LEFT: measure_ends(left, tex, -1, p.window, p.min_boundary),
                 LinePosition.RIGHT: measure_ends(right, tex, +1, p.window, p.min_boundary)}
        left_ij, right_ij = (place_ends(m, tex, p.refine, p.outset) for m in sides.values())
        fit_sides(det, view, left_ij, right_ij, settings=p.ransac,
                  rng=self.rng, consistency=self.consistency, source=p.name,
                  positions=(LinePosition.LEFT, LinePosition.RIGHT), kind=LineKind.ROAD_EDGE,
                  far=p.far * 1.2, half_width=p.half_width, window=p.endpoint_window, max_jump=p.endpoint_jump)
        # Sides bordering paint, a curb or a barrier rather than rough ground lose confidence, and
        # so do sides whose outside is hardly rougher than the road (no boundary to speak of).
        factor = {pos: confidence_factor(beyond_contrast(m), p.contrast_full, p.contrast_zero)
                  * weak_boundary_factor(outside_contrast(m), p.weak_zero, p.weak_full) for pos, m in sides.items()}
        det.fits = [replace(f, strength=f.strength * factor[f.position]) for f in det.fits]
        self.track.update(det.fits)
        return det
