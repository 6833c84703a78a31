"""The Color Roadbed Detector's core (thesis 6.2).

On a heavily downsampled image, each row gets a window as wide as the road is expected to
appear there (road width from the context, through the calibration). The window slides across
the chosen colour plane to the shift with 1) the largest sum, 2) the smallest sum, or 3) the
smallest summed |pixel - target|, the target learned from a training line drawn down the image
along the last reported centreline. The window ends are filtered for consistency and go through
RANSAC; the lines are always road edges, so they get curb positions.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

import cv2
import numpy as np
from pydantic import Field

from modules.color_roadbed.ends import road_beyond, step_ends
from modules.detect_common.frame import plane
from modules.detect_common.ground import ScaledView
from modules.detect_common.lines import Consistency, RansacSettings
from modules.detect_common.refine import refine_ends
from modules.detect_common.result import Detection
from modules.detect_common.sides import fit_sides
from modules.detect_common.track import CentreTrack, TrackParams
from modules.lanegeom import CameraCalibration, Fit
from modules.lanegeom.ransac import match_cutoff
from topics.messages.lines import LineKind, LinePosition, RoadContext


class ColorRoadbedParams(TrackParams):
    model_config = {"extra": "forbid"}
    name: str = Field("color_roadbed", description="detector name (LineFit.source)")
    plane: Literal["blue", "green", "red", "gray"] = Field("blue", description="colour plane searched")
    mode: Literal["max", "min", "target"] = Field("target", description="maximise, minimise, or match a learned target")
    downsample: int = Field(8, ge=1, le=32, description="image size divisor (640x480 -> 80x60)")
    road_width: float = Field(0.0, ge=0, description="m; 0 = context lane_width * num_lanes, else default_road_width")
    default_road_width: float = Field(7.2, gt=0, description="m, without a context")
    near: float = Field(4.0, ge=0, description="m: nearest row used")
    far: float = Field(30.0, gt=0, description="m: farthest row used")
    half_width: float = Field(12.0, gt=0, description="m: endpoints farther to the side are dropped")
    min_visible: float = Field(0.5, gt=0, le=1, description="share of a window that must lie inside the image")
    blur: int = Field(3, ge=0, description="Gaussian low-pass kernel on the small image, px")
    probe: int = Field(3, ge=1, description="end_search 0: px beyond each window end compared with the window")
    min_contrast: float = Field(21.0, ge=0, description="grey levels the outside must score worse than the inside "
                                "for the end to be an edge (endpoint filtering; with end_search, the two levels "
                                "of the end's split)")
    refine: int = Field(1, ge=0, description="px around each window end searched for the sub-pixel boundary; 0 = off")
    end_search: float = Field(1.0, ge=0, description="m either side of each window end searched for the row's own "
                              "road boundary (ends.py); 0 = the window's ends")
    end_search_px: int = Field(12, ge=1, description="px cap of that search")
    max_inside: float = Field(15.0, ge=0, description="target mode with end_search: grey levels the road side of an "
                              "end may differ from the target on average; 0 = no limit")
    beyond_reach: float = Field(4.0, ge=0, description="m beyond each end searched for the row looking like the "
                                "window again (a band such as a sidewalk, not the road's end)")
    beyond_run: float = Field(0.6, gt=0, description="m of window-like row beyond an end that count")
    band_weight: float = Field(1.0, ge=0, le=1, description="share of confidence lost by a fit all of whose ends "
                               "have window-like row beyond them")
    lone_weight: float = Field(1.0, ge=0, le=1, description="share of confidence lost by a fit all of whose ends "
                               "have a row whose other end is in the image but no edge")
    endpoint_window: int = Field(5, ge=3, description="rows in the running median of endpoint filtering")
    endpoint_jump: float = Field(0.6, gt=0, description="m an endpoint may stray from that median")
    ransac: RansacSettings = Field(default_factory=lambda: RansacSettings(cutoff_near=0.3, cutoff_far=0.6,
                                                                          min_points=5, count_norm=20, max_a=0.03,
                                                                          max_b=1.5))
    consistency_weight: float = Field(0.3, ge=0, le=1, description="share of confidence earned by agreeing with the last frame")
    seed: int = Field(0, ge=0, description="random seed of the RANSAC draws")


class ColorRoadbed:
    def __init__(self, params: ColorRoadbedParams | None = None) -> None:
        self.p = params or ColorRoadbedParams()
        self.rng = np.random.default_rng(self.p.seed)
        self.consistency = Consistency(self.p.consistency_weight, 0.5)
        self.target: float | None = None
        self.track = CentreTrack.from_params(self.p)

    def _slide(self, vals: np.ndarray, rows: np.ndarray, wpx: np.ndarray, w: int, det: Detection,
               view: ScaledView, width_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Every row's window slid at once; (left, right) edge endpoints (n, 2) working px.

        Pixels beyond the image count as the row's mean, so a window may hang off one side (a
        road wider than the view) while keeping `min_visible` of itself inside.
        """
        p = self.p
        n = rows.size
        sign = -1.0 if p.mode == "max" else 1.0  # minimise sign * sum
        v = sign * vals
        pad = int(wpx.max())
        padded = np.concatenate([np.repeat(v.mean(axis=1, keepdims=True), pad, 1), v,
                                 np.repeat(v.mean(axis=1, keepdims=True), pad, 1)], axis=1)
        cs = np.concatenate([np.zeros((n, 1)), np.cumsum(padded, axis=1)], axis=1)
        starts = np.arange(-pad, w)  # window start column, may be off the image
        lo = starts[None, :] + pad
        hi = lo + wpx[:, None]
        ok = hi <= cs.shape[1] - 1
        r_idx = np.arange(n)[:, None]
        sums = np.where(ok, cs[r_idx, np.minimum(hi, cs.shape[1] - 1)] - cs[r_idx, lo], np.inf)
        inside = np.minimum(starts[None, :] + wpx[:, None], w) - np.maximum(starts[None, :], 0)
        sums[inside < p.min_visible * wpx[:, None]] = np.inf
        best = np.argmin(sums, axis=1)
        k = starts[best]
        inner = sums[np.arange(n), best] / wpx
        ends = np.column_stack([np.maximum(k, 0), rows, np.minimum(k + wpx, w) - 1, rows]).astype(float)
        det.curves += list(view.to_full(ends.reshape(-1, 2)).reshape(-1, 2, 2))
        left, right, self.band, self.lone = self._ends(v, rows, k, wpx, inner, w, width_m)
        return left.astype(float), right.astype(float)

    def _ends(self, v: np.ndarray, rows: np.ndarray, k: np.ndarray, wpx: np.ndarray, inner: np.ndarray, w: int,
              width_m: float) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray],
                                       tuple[np.ndarray, np.ndarray]]:
        """Endpoint filtering of the windows at columns k..k+wpx: the (left, right) edge ends
        (n, 2) working px and, for each, whether it bounds a band and whether its row's other
        end shows more road (both sides at once: row i left, row n + i right)."""
        p = self.p
        n = rows.size
        vv = np.vstack([v, v])
        out = np.concatenate([-np.ones(n), np.ones(n)])
        ends = np.concatenate([k - 0.5, k + wpx - 0.5]).astype(float)
        in_img = np.concatenate([k > 0, k + wpx < w])  # the window's end is no image border
        # Mean of the `probe` pixels just outside each end (prefix sums of the rows).
        cv = np.concatenate([np.zeros((2 * n, 1)), np.cumsum(vv, axis=1)], axis=1)
        base = np.where(out < 0, ends + 0.5 - p.probe, ends + 0.5).astype(int)
        a, b = np.clip(base, 0, w), np.clip(base + p.probe, 0, w)
        ii = np.arange(2 * n)
        with np.errstate(invalid="ignore", divide="ignore"):
            hi = (cv[ii, b] - cv[ii, a]) / (b - a)
        lo = np.concatenate([inner, inner])
        # A window end at or beyond the image border is no edge, nor is one where the pixels
        # just outside score like those inside (road continuing past the window).
        keep = in_img & (hi - lo >= p.min_contrast)
        if p.end_search > 0:
            # Each end to the row's own boundary near it (ends.py): the window is as wide as
            # the expected road, the visible pavement often narrower.
            px_m = np.concatenate([wpx, wpx]) / width_m
            ends, lo, hi = step_ends(vv, ends, out, np.clip(np.round(p.end_search * px_m), 1, p.end_search_px))
            keep = np.where(out < 0, ends > 0.5, ends < w - 1.5) & (hi - lo >= p.min_contrast)
            if p.mode == "target" and p.max_inside > 0:
                keep &= lo <= p.max_inside  # the road side must look like the road learned
        # Each end to the sub-pixel crossing of the row's profile (refine.py): a working
        # pixel is 15 cm at 15 m.
        x = refine_ends(vv, ends, out, lo, hi, p.refine)
        # Doubtful ends (confidence, _discount): one whose row looks like the window again a
        # little beyond it (a band: sidewalk, grass strip), and one whose row's other end lies
        # in the image but is no edge (the road is wider than the window there).
        band = np.zeros(2 * n, dtype=bool)
        if p.band_weight > 0 and keep.any():
            px_m = np.concatenate([wpx, wpx])[keep] / width_m
            band[keep] = road_beyond(vv[keep], x[keep], out[keep], 0.5 * (lo + hi)[keep],
                                     np.maximum(1, np.round(p.beyond_reach * px_m)),
                                     np.maximum(2, np.round(p.beyond_run * px_m)))
        lone = np.roll(in_img & ~keep, n)  # row i's other end is row i + n's (mod 2n)
        kl, kr = keep[:n], keep[n:]
        left = np.column_stack([x[:n], rows])[kl]
        right = np.column_stack([x[n:], rows])[kr]
        return left, right, (band[:n][kl], band[n:][kr]), (lone[:n][kl], lone[n:][kr])

    def road_width(self, ctx: RoadContext | None) -> float:
        if self.p.road_width > 0:
            return self.p.road_width
        return ctx.lane_width * ctx.num_lanes if ctx is not None else self.p.default_road_width

    def detect(self, bgr: np.ndarray, cal: CameraCalibration, ctx: RoadContext | None = None) -> Detection:
        p = self.p
        h0, w0 = bgr.shape[:2]
        small = cv2.resize(bgr, (max(8, w0 // p.downsample), max(8, h0 // p.downsample)), interpolation=cv2.INTER_AREA)
        img = plane(small, p.plane)
        if p.blur >= 3:
            img = cv2.GaussianBlur(img, (p.blur | 1, p.blur | 1), 0)
        h, w = img.shape
        view = ScaledView.of(cal, cal.size, (w, h))
        width = self.road_width(ctx)
        centre = self.track.centre(ctx, width)
        rows, cx, wpx = self._rows(view, h, centre, width)
        det = Detection()
        if rows.size == 0:
            self.track.update([])
            return det
        vals = img.astype(np.float32)
        if p.mode == "target":
            self.target = self._train(vals, view, centre)
            vals = np.abs(vals - self.target)
        left, right = self._slide(vals[rows], rows, wpx, w, det, view, width)
        fit_sides(det, view, left, right, settings=p.ransac,
                  rng=self.rng, consistency=self.consistency, source=p.name,
                  positions=(LinePosition.LEFT_CURB, LinePosition.RIGHT_CURB), kind=LineKind.ROAD_EDGE,
                  far=p.far * 1.2, half_width=p.half_width, window=p.endpoint_window, max_jump=p.endpoint_jump)
        if (p.band_weight > 0 or p.lone_weight > 0) and det.fits:
            xy = view.to_ground(np.vstack([left, right]))  # one mapping for both sides
            det.fits = [self._discount(f, (xy[:len(left)], xy[len(left):])) for f in det.fits]
        self.track.update(det.fits)
        return det

    def _inliers(self, f: Fit, xy: np.ndarray) -> np.ndarray:
        """Mask of the ground points `xy` that the fit passes within RANSAC's cutoff."""
        cut = match_cutoff(xy[:, 1], self.p.ransac.params(top_k=1))
        with np.errstate(invalid="ignore"):
            return ((np.abs(xy[:, 0] - f.x_at(xy[:, 1])) <= cut) & (xy[:, 1] >= f.start - 1e-6)
                    & (xy[:, 1] <= f.valid_length + 1e-6))

    def _discount(self, f: Fit, xy: tuple[np.ndarray, np.ndarray]) -> Fit:
        """Confidence lowered by the shares of the fit's ends that are doubtful (_ends)."""
        side = 0 if f.position == LinePosition.LEFT_CURB else 1
        inl = self._inliers(f, xy[side])
        if not inl.any():
            return f
        keep = (1.0 - self.p.band_weight * float(self.band[side][inl].mean())) * (
            1.0 - self.p.lone_weight * float(self.lone[side][inl].mean()))
        return replace(f, strength=f.strength * keep)

    def _rows(self, view: ScaledView, h: int, centre: np.ndarray,
              width_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows with ground between near and far, the road centre's column and the window width."""
        jj = np.arange(h)
        cols = np.full(h, view.cal.size[0] * view.sx / 2)
        y = view.to_ground(np.column_stack([cols, jj]))[:, 1]
        ok = np.isfinite(y) & (y >= self.p.near) & (y <= self.p.far)
        rows, y = jj[ok], y[ok]
        if rows.size == 0:
            return rows, rows, rows
        cx = centre[0] * y * y + centre[1] * y + centre[2]
        ends = view.to_image(np.vstack([np.column_stack([cx - width_m / 2, y]), np.column_stack([cx + width_m / 2, y])]))
        n = rows.size
        wpx = np.abs(ends[n:, 0] - ends[:n, 0])
        good = np.isfinite(wpx)
        return rows[good], ends[:n, 0][good], np.maximum(2, np.round(wpx[good]).astype(int))

    def _train(self, vals: np.ndarray, view: ScaledView, centre: np.ndarray) -> float:
        """Target intensity: median along the training line down the last centreline (6.2)."""
        y = np.linspace(self.p.near, min(self.p.far, 15.0), 25)
        x = centre[0] * y * y + centre[1] * y + centre[2]
        ij = np.round(view.to_image(np.column_stack([x, y]))).astype(float)
        h, w = vals.shape
        ok = np.all(np.isfinite(ij), axis=1)
        ij = ij[ok].astype(int)
        ij = ij[(ij[:, 0] >= 0) & (ij[:, 0] < w) & (ij[:, 1] >= 0) & (ij[:, 1] < h)]
        if len(ij) == 0:
            return float(np.median(vals[h // 2:, w // 3: 2 * w // 3]))
        return float(np.median(vals[ij[:, 1], ij[:, 0]]))

