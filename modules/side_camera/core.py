"""The Side Camera Road Detector's core (thesis 6.4).

The Texture Road Detector's classification on a side camera, with the boundary lines
propagating vertically: each column grows up from the bottom of the image (the road beside the
vehicle) until it meets the texture boundary; the column tops go to the local frame and a single
RANSAC fit is found for the camera.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from modules.detect_common.endpoints import consistent_endpoints
from modules.detect_common.ground import in_range
from modules.detect_common.lines import Consistency, RansacSettings, ransac_lines
from modules.detect_common.result import Detection, Rejected
from modules.lanegeom import CameraCalibration
from modules.texture_road.core import TextureParams, classify, seed_points
from topics.messages.lines import LineKind, LinePosition, RoadContext


class SideCameraParams(TextureParams):
    name: str = Field("side_camera", description="detector name (LineFit.source)")
    side: Literal["left", "right"] = Field("left", description="which side the camera looks at")
    seed_near: float = Field(0.0, description="m: the road seed patch starts this far ahead")
    seed_far: float = Field(3.0, description="m: and ends here")
    seed_offset: float = Field(1.2, ge=0, description="m: seed patch centre out from the vehicle's centre line "
                               "(just beyond its side: road whatever lane it drives in)")
    seed_half_width: float = Field(0.2, gt=0, description="m: seed patch half width")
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
    seed: int = Field(0, description="random seed of the RANSAC draws")


class SideCamera:
    def __init__(self, params: SideCameraParams | None = None) -> None:
        self.p = params or SideCameraParams()
        self.rng = np.random.default_rng(self.p.seed)
        self.consistency = Consistency(self.p.consistency_weight, 0.5, far=8.0)

    def detect(self, bgr: np.ndarray, cal: CameraCalibration, ctx: RoadContext | None = None) -> Detection:
        p = self.p
        sign = -1.0 if p.side == "left" else 1.0
        mask, view = classify(bgr, cal, p, seed_points(p, np.zeros(3), sign * p.seed_offset))
        h, w = mask.shape
        det = Detection()
        cols = np.arange(0, w, p.column_step)
        sub = mask[:, cols]
        # Run length of road from the bottom of each column: first non-road pixel going up.
        up = sub[::-1]
        run = np.where((~up).any(axis=0), np.argmax(~up, axis=0), h)
        good = (run > 0) & (run < h)  # starts on road, ends before the top
        # The variance window reads road next to the boundary as rough: move the top out by half.
        tops = np.column_stack([cols, h - run - 0.5 - p.window // 2]).astype(float)
        det.curves = [view.to_full(np.array([[c, h - 1], [c, h - r]], float)) for c, r in zip(cols, run, strict=True)]
        ij = tops[good]
        pos = LinePosition.LEFT if p.side == "left" else LinePosition.RIGHT
        if len(ij) == 0:
            return det
        xy = view.to_ground(ij)
        ok = in_range(xy, -5.0, p.far, p.half_width)
        keep = consistent_endpoints(np.where(ok, xy[:, 0], np.nan), p.endpoint_window, p.endpoint_jump)
        if (ok & ~keep).any():
            det.rejected.append(Rejected("endpoint", view.to_full(ij[ok & ~keep])))
        det.points = view.to_full(ij[keep])
        found = ransac_lines(xy[keep], p.ransac, 1, self.rng, source=p.name, position=pos, kind=LineKind.ROAD_EDGE)
        det.fits = self.consistency.apply([f.fit for f in found])
        return det
