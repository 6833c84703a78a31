"""The Side Camera Road Detector's core (thesis 6.4).

The Texture Road Detector's method (6.3: a texture classification, boundary lines grown until
they meet the texture boundary, RANSAC on their ends) on a side camera, with the lines
propagating vertically: each column grows up from the bottom of the image (the ground just
beside the vehicle) until it meets the texture boundary, and a single fit is found per camera.
The texture is detect_common.texture's local variance, by default normalised by the local mean
(a shadow scales both alike, so shadow edges on the road do not read as texture); the boundary
is measured in each frame between the road's and the outside's texture levels (`columns.py`),
and placed by brightness (our additions, see docs/detectors.md).
"""

from __future__ import annotations

from typing import Literal

import cv2
import numpy as np
from pydantic import Field

from modules.detect_common.endpoints import consistent_endpoints
from modules.detect_common.frame import plane
from modules.detect_common.ground import ScaledView, in_range
from modules.detect_common.lines import Consistency, RansacSettings, ransac_lines
from modules.detect_common.result import Detection, Rejected
from modules.detect_common.seed import patch_points, seed_mask
from modules.detect_common.texture import local_moments
from modules.lanegeom import CameraCalibration
from modules.side_camera.columns import (
    column_tops,
    level_share,
    measure_levels,
    refine_tops,
    road_share,
    step_tops,
)
from topics.messages.lines import LineKind, LinePosition, RoadContext
from topics.runtime import FiniteParams


class SideCameraParams(FiniteParams):
    model_config = {"extra": "forbid"}
    name: str = Field("side_camera", description="detector name (LineFit.source)")
    side: Literal["left", "right"] = Field("left", description="which side the camera looks at")
    plane: str = Field("gray", description="image plane classified")
    texture: Literal["variance", "normalised"] = Field("normalised", description="texture measure: log local "
                                                       "variance, or that less 2 log local mean (shadow-free)")
    downsample: int = Field(4, ge=1, le=16, description="image size divisor (640x480 -> 160x120)")
    window: int = Field(7, ge=3, description="px: local-variance window")
    seed_near: float = Field(0.0, description="m: the road seed patch starts this far ahead")
    seed_far: float = Field(3.0, description="m: and ends here")
    seed_offset: float = Field(1.0, ge=0, description="m: seed patch centre out from the vehicle's centre line "
                               "(just beyond its side: road whatever lane it drives in)")
    seed_half_width: float = Field(0.15, gt=0, description="m: seed patch half width")
    min_contrast: float = Field(1.5, ge=0, description="outside texture level over the road's, in road spreads, "
                                "below which the frame shows no boundary (seed off the road, or no road)")
    split: float = Field(0.5, ge=0, le=1, description="where between the road (0) and outside (1) texture levels "
                         "a pixel counts half road")
    min_boundary: float = Field(4.0, gt=0, description="px of net outside a column must meet to stop (a boundary, "
                                "not a rough blotch in the road)")
    refine: int = Field(3, ge=0, description="px either side of a column top over which it is placed by area")
    level_plane: str = Field("blue", description="plane whose brightness places each top between the road's and "
                             "the outside's levels ('' = off)")
    level_above: int = Field(24, ge=1, description="px beyond (above) the texture top searched by brightness: the "
                             "variance window and rough tufts near the edge put the texture top inside the road")
    level_below: int = Field(4, ge=0, description="px inside (below) the texture top searched by brightness")
    level_pool: int = Field(5, ge=1, description="px of neighbouring columns whose brightness is pooled (a tuft is "
                            "judged with its neighbours)")
    level_contrast: float = Field(15.0, ge=0, description="grey levels between road and outside brightness below "
                                  "which the texture top is kept")
    gate_plane: str = Field("chroma", description="plane of the gate: a colour plane, 'gray', or 'chroma' "
                            "(100 (2G - R - B) / (R + G + B): green against grey, unchanged in a shadow); '' = off")
    gate_sigma: float = Field(2.0, ge=0, description="road spreads (of the gate plane at the seed) still road")
    gate_band: float = Field(20.0, ge=0, description="gate-plane units beyond that over which the gate falls to 0 "
                             "(0 = off)")
    outset: float = Field(3.0, description="px a texture-only column top is moved out (up): the variance window "
                          "reads road next to the boundary as rough (half the window); not applied to tops placed by "
                          "brightness")
    column_step: int = Field(2, ge=1, description="px between grown columns")
    far: float = Field(15.0, gt=0, description="m: column tops farther ahead are dropped")
    half_width: float = Field(10.0, gt=0, description="m: column tops farther to the side are dropped")
    endpoint_window: int = Field(7, ge=3, description="columns in the running median of endpoint filtering")
    endpoint_jump: float = Field(0.5, gt=0, description="m a column top may stray from that median")
    # 1st order: the side view spans 4-5 m of road, too short for a curvature (as the Edge
    # Crawler's short curves, 7.2.3); 2nd-order fits of its ragged edge bent past max_a.
    ransac: RansacSettings = Field(default_factory=lambda: RansacSettings(order=1, cutoff_near=0.2, cutoff_far=0.4,
                                                                          min_points=6, count_norm=30))
    consistency_weight: float = Field(0.3, ge=0, le=1, description="share of confidence earned by agreeing with the last frame")
    seed: int = Field(0, ge=0, description="random seed of the RANSAC draws")


def gate_values(bgr: np.ndarray, name: str) -> np.ndarray:
    """The gate's plane: `plane()`'s, or 'chroma', an excess-green chromaticity (float32)."""
    if name != "chroma":
        return plane(bgr, name).astype(np.float32)
    b, g, r = (bgr[:, :, k].astype(np.float32) for k in range(3))
    return 100.0 * (2.0 * g - r - b) / (r + g + b + 1.0)


def texture_of(gray: np.ndarray, window: int, kind: str) -> np.ndarray:
    """detect_common.texture's log local variance; 'normalised' subtracts 2 log of the local mean
    (the log of the squared coefficient of variation), which a shadow leaves unchanged."""
    mean, tex = local_moments(gray, window)
    if kind == "normalised":
        tex = tex - 2.0 * np.log(mean + 1.0)
    return tex


class SideCamera:
    def __init__(self, params: SideCameraParams | None = None) -> None:
        self.p = params or SideCameraParams()
        self.rng = np.random.default_rng(self.p.seed)
        self.consistency = Consistency(self.p.consistency_weight, 0.5, far=8.0)

    def detect(self, bgr: np.ndarray, cal: CameraCalibration, ctx: RoadContext | None = None) -> Detection:
        p = self.p
        det = Detection()
        h0, w0 = bgr.shape[:2]
        w, h = max(8, w0 // p.downsample), max(8, h0 // p.downsample)
        small = cv2.resize(bgr, (w, h), interpolation=cv2.INTER_AREA)
        tex = texture_of(plane(small, p.plane), p.window, p.texture)
        view = ScaledView.of(cal, cal.size, (w, h))
        sign = -1.0 if p.side == "left" else 1.0
        patch = patch_points(p.seed_near, p.seed_far, p.seed_half_width, lateral=sign * p.seed_offset)
        seed = seed_mask(view, w, h, patch)
        levels = measure_levels(tex, seed)
        if levels is None or levels.contrast < p.min_contrast:
            return det
        cols = np.arange(0, w, p.column_step)
        share = road_share(tex, levels, p.split)
        gated = p.gate_band > 0 and bool(p.gate_plane)
        both = np.minimum(share, self._gate(gate_values(small, p.gate_plane), seed)) if gated else share
        top = column_tops(both, cols, p.min_boundary, p.refine)
        good = np.isfinite(top)
        placed = None
        if p.level_plane and good.any():
            placed = self._place_by_level(plane(small, p.level_plane).astype(np.float32), tex, levels.outside, seed,
                                          cols, top)
        if placed is not None:
            top = placed
        else:
            # A texture top lies half a variance window inside the boundary; one the gate
            # stopped first (lower than the texture alone would) does not.
            outset = np.full(len(cols), p.outset)
            if gated:
                outset[~(top <= column_tops(share, cols, p.min_boundary, p.refine) + 1.0)] = 0.0
            top = top - outset
        ends = view.to_full(np.column_stack([np.repeat(cols[good], 2), np.column_stack(
            [np.full(good.sum(), h - 1.0), top[good]]).ravel()]))
        det.curves = list(ends.reshape(-1, 2, 2))
        if not good.any():
            return det
        ij = np.column_stack([cols[good], top[good]]).astype(float)
        xy = view.to_ground(ij)
        ok = in_range(xy, -5.0, p.far, p.half_width)
        keep = consistent_endpoints(np.where(ok, xy[:, 0], np.nan), p.endpoint_window, p.endpoint_jump)
        if (ok & ~keep).any():
            det.rejected.append(Rejected("endpoint", view.to_full(ij[ok & ~keep])))
        det.points = view.to_full(ij[keep])
        pos = LinePosition.LEFT if p.side == "left" else LinePosition.RIGHT
        found = ransac_lines(xy[keep], p.ransac, 1, self.rng, source=p.name, position=pos, kind=LineKind.ROAD_EDGE)
        det.fits = self.consistency.apply([f.fit for f in found])
        return det

    def _gate(self, values: np.ndarray, seed: np.ndarray) -> np.ndarray:
        """Road share by the gate plane: 1 within `gate_sigma` road spreads of the seed's level, 0
        another `gate_band` beyond (a surface change: grass; by chromaticity, not a shadow)."""
        p = self.p
        v = cv2.blur(values.astype(np.float32), (3, 3))
        road = float(np.median(v[seed]))
        spread = float(1.4826 * np.median(np.abs(v[seed] - road)))
        d = np.abs(v - road) - p.gate_sigma * spread
        return np.clip(1.0 - d / p.gate_band, 0.0, 1.0)

    def _place_by_level(self, values: np.ndarray, tex: np.ndarray, rough: float, seed: np.ndarray,
                        cols: np.ndarray, top: np.ndarray) -> np.ndarray | None:
        """Each texture top moved to where the brightness steps from the road's level (the
        seed's median) to the outside's (the median of the clearly rough pixels beyond the
        tops), searched from `level_below` px inside to `level_above` px beyond, then placed by
        area over `refine` px; None (the texture tops stand) where the two levels differ by
        less than `level_contrast`."""
        p = self.p
        h = values.shape[0]
        beyond = np.zeros(values.shape, bool)
        ok = np.isfinite(top)
        beyond[:, cols[ok]] = np.arange(h)[:, None] < top[ok][None, :]
        inside = float(np.median(values[seed]))
        pick = beyond & (tex >= rough)
        if pick.sum() < 10:
            return None
        outside = float(np.median(values[pick]))
        if abs(inside - outside) < p.level_contrast:
            return None
        share = level_share(values, inside, outside)
        if p.level_pool > 1:
            share = cv2.blur(share.astype(np.float32), (p.level_pool, 1), borderType=cv2.BORDER_REFLECT)
        share = share[:, cols]
        moved = step_tops(share, top, p.level_above, p.level_below)
        if p.refine > 0:
            moved = refine_tops(share, moved, p.refine)
        return np.where(ok, moved, top)
