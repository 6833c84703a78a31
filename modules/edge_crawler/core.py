"""The Edge Crawler's pure core (thesis section 7): BGR image + calibration + context -> lines.

Pipeline (figure 10): preprocessing (7.1) -> curve extraction on the blue and red planes ->
simple filtering (7.2.1) -> curve breakup (7.2.2) -> curve fit filtering in local coordinates
(7.2.3) -> expectation filtering with A1 (7.2.4) -> confidence and valid length (7.3).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from pydantic import Field

from modules.detect_common.context import is_straight, predicted_fits
from modules.detect_common.frame import plane
from modules.detect_common.ground import GroundTable, TableCache, in_range
from modules.detect_common.result import Detection, Rejected
from modules.edge_crawler.arrays import append, offsets, prepend, split_rows, take_rows
from modules.edge_crawler.breakup import break_up_many, thin_centrelines
from modules.edge_crawler.curves import Curve, extract_curves, gradients
from modules.edge_crawler.localfit import batch_fit_x_of_y
from modules.edge_crawler.pairing import (
    ground_x_direction,
    nearest_partner_shift,
    parallel_pairs,
    rising,
    sample_fits,
)
from modules.edge_crawler.support import support
from modules.lanegeom import CameraCalibration, Fit, stack_coeffs
from modules.lanegeom.difference import difference_matrix, fit_difference
from topics.messages.lines import LineKind, RoadContext
from topics.runtime import FiniteParams

Plane = Literal["blue", "green", "red", "gray"]


class EdgeCrawlerParams(FiniteParams):
    """Every knob of section 7; defaults are the NQE setup where the thesis gives one."""

    model_config = {"extra": "forbid"}
    name: str = Field("edge_crawler", description="detector name (LineFit.source)")
    # 7.1 preprocessing
    downsample: int = Field(4, ge=1, le=16, description="image size divisor: 2 (640x480 -> 320x240) or 4 (-> 160x120)")
    equalize: bool = Field(False, description="histogram equalisation; off at the NQE (high contrast)")
    blur: int = Field(3, ge=0, le=15, description="Gaussian low-pass kernel, px (0 = none; odd)")
    planes: list[Plane] = Field(["blue", "red"], description="colour planes: blue for edges, red for yellow paint")
    canny_low: float = Field(40.0, ge=0, description="Canny hysteresis low threshold")
    canny_high: float = Field(100.0, ge=0, description="Canny hysteresis high threshold")
    strength_norm: float = Field(400.0, gt=0, description="Sobel |gx|+|gy| that counts as strength 1")
    # 7.2.1 simple filtering
    min_length_px: int = Field(8, ge=2, description="minimum curve length, working-image pixels")
    min_strength: float = Field(0.1, ge=0, le=1, description="minimum mean edge strength 0..1")
    # 7.2.2 breakup
    thin_closed_px: float = Field(4.0, ge=0, description="px: a closed curve this thin is taken as its centre line (paint dashes)")
    breakup_mse: float = Field(0.5, ge=0, description="px^2: 2nd-order image fit mse that accepts a curve")
    breakup_chord: float = Field(1.5, ge=0, description="px: max distance from the endpoint chord that accepts it")
    # 7.2.3 curve fit filtering
    near: float = Field(0.0, ge=0, description="m: ground points nearer than this are dropped")
    far: float = Field(50.0, gt=0, description="m: ground points farther than this are dropped")
    half_width: float = Field(15.0, gt=0, description="m: ground points farther to the side are dropped")
    short_length: float = Field(6.0, ge=0, description="m: curves shorter than this get 1st-order fits")
    fit_mse: float = Field(0.02, gt=0, description="m^2: local fit mse cutoff")
    pair_width: float = Field(0.4, ge=0, description="m: near-parallel edges at most this far apart around a bright band are one stripe (0 = off)")
    pair_min_width: float = Field(0.04, ge=0, description="m: ... and at least this far apart")
    pair_tolerance: float = Field(0.3, gt=0, description="m: their separation varies by at most this over the overlap")
    pair_overlap: float = Field(1.0, ge=0, description="m of road the two must share")
    pair_window: float = Field(10.0, gt=0, description="m: only the nearest this much of their overlap is compared")
    pair_contrast: float = Field(16.0, ge=0, description="Sobel units: mean gradient into the band at one edge and out of it at the other")
    # 7.2.4 expectation filtering
    expect_distance: float = Field(25.0, gt=0, description="m: A1 is taken out to this distance")
    expect_cutoff: float = Field(1.5, gt=0, description="m^2: A1 cutoff to the nearest predicted line (set high)")
    # 7.3 confidence
    w_strength: float = Field(0.2, ge=0, description="weight of the mean edge strength")
    w_length: float = Field(0.8, ge=0, description="weight of the length score")
    length_norm: float = Field(15.0, gt=0, description="m of road a curve spans for a full length score")
    w_near: float = Field(0.5, ge=0, description="weight of the nearness penalty")
    near_free: float = Field(8.0, ge=0, description="m: curves starting nearer get no penalty")
    near_norm: float = Field(20.0, gt=0, description="m beyond near_free for the full penalty")
    min_confidence: float = Field(0.1, ge=0, le=1, description="lines whose 7.3 score is below this are not published (0 = all, as the thesis)")
    # Our addition to 7.3 (see `support`); the lane width is the context's, else the prior below
    w_lane: float = Field(0.4, ge=0, description="lost by a line with no credible parallel line a whole number of lane widths away")
    w_exterior: float = Field(0.3, ge=0, description="lost by a line beyond a credible parallel line, not a lane width beyond it")
    support_min: float = Field(0.3, ge=0, le=1, description="7.3 score of a line that counts as credible for the two terms above")
    support_tolerance: float = Field(0.5, gt=0, description="m: parallel = separation varies by at most this")
    support_overlap: float = Field(3.0, ge=0, description="m of road two lines must share to be compared")
    boundary_width: float = Field(1.0, ge=0, description="m: lines closer than this are one boundary (paint beside a curb)")
    lane_tolerance: float = Field(0.25, ge=0, description="share of a lane width a lane-width gap may be off")
    default_lane_width: float = Field(3.6, ge=0, description="m: the lane width of the two terms above without a "
                                      "context (an RNDF's usual 12 ft); 0 = without a context, 7.3's score alone")
    default_lanes: int = Field(2, ge=1, description="lanes of the road without a context, for the same terms")
    dedupe: float = Field(0.01, ge=0, description="m^2: fits this close (A1) to a better one are dropped; 0 = keep all")


@dataclass(slots=True)
class Candidate:
    """A fit that passed 7.2.3, with its ground points, its pixels, their colour plane and the
    farthest of its points (m ahead)."""

    fit: Fit
    xy: np.ndarray
    seg: np.ndarray
    plane: str
    far: float


def _refit(f: Fit, c: float | None = None, strength: float | None = None) -> Fit:
    """`f` with a new offset c or strength (`dataclasses.replace` costs more per call)."""
    return Fit(f.a, f.b, f.c if c is None else c, f.valid_length, f.strength if strength is None else strength,
               f.sources, f.position, f.start, f.kind)


def _split(arr: np.ndarray, lengths: list[int]) -> list[np.ndarray]:
    """`arr` cut into consecutive pieces of `lengths` rows."""
    return split_rows(arr, np.cumsum(lengths)[:-1]) if lengths else []


def in_range_runs(curves: list[np.ndarray], ok_px: np.ndarray) -> list[tuple[np.ndarray, int]]:
    """The contiguous stretches of each ordered curve whose pixels are all `ok_px`, with the
    curve's index, in curve order (all curves in one pass)."""
    if not curves:
        return []
    pix = np.vstack(curves)
    ok = ok_px[pix[:, 1], pix[:, 0]]
    lengths = [len(c) for c in curves]
    same = np.repeat(np.arange(len(curves)), lengths)
    same = same[1:] == same[:-1]  # pixel k + 1 continues pixel k's curve
    starts = np.flatnonzero(ok & ~prepend(False, ok[:-1] & same))
    ends = np.flatnonzero(ok & ~append(ok[1:] & same, False)) + 1
    owner = np.searchsorted(np.cumsum(lengths), starts, side="right")
    return [(pix[a:b], int(k)) for a, b, k in zip(starts.tolist(), ends.tolist(), owner.tolist(), strict=True)]


class EdgeCrawler:
    """Stateless apart from its parameters; call `detect` once per frame."""

    def __init__(self, params: EdgeCrawlerParams | None = None) -> None:
        self.p = params or EdgeCrawlerParams()
        self.tables = TableCache()
        self._mask_for: GroundTable | None = None
        self._mask = np.zeros((0, 0), bool)
        self._xdir_for: GroundTable | None = None
        self._sources = frozenset({self.p.name})
        self._xdir = np.zeros((0, 0, 2))

    def preprocess(self, bgr: np.ndarray) -> dict[str, np.ndarray]:
        """7.1: downsample, optional equalisation, low-pass; one image per plane."""
        h, w = bgr.shape[:2]
        size = (max(8, w // self.p.downsample), max(8, h // self.p.downsample))
        small = cv2.resize(bgr, size, interpolation=cv2.INTER_AREA)
        out = {}
        for name in self.p.planes:
            img = plane(small, name)
            if self.p.equalize:
                img = cv2.equalizeHist(img)
            if self.p.blur >= 3:
                k = self.p.blur | 1
                img = cv2.GaussianBlur(img, (k, k), 0)
            out[name] = img
        return out

    def detect(self, bgr: np.ndarray, cal: CameraCalibration, ctx: RoadContext | None = None) -> Detection:
        p = self.p
        planes = self.preprocess(bgr)
        work = next(iter(planes.values()))
        table = self.tables.get(cal, work.shape[1], work.shape[0])
        view = table.view
        det = Detection()
        curves: list[Curve] = []
        grads = {name: gradients(img) for name, img in planes.items()}
        for name, img in planes.items():
            curves += extract_curves(img, name, p.canny_low, p.canny_high, p.strength_norm, grads[name])
        predicted = predicted_fits(ctx)
        straight = is_straight(ctx)
        fits: list[Fit] = []
        segments: list[tuple[np.ndarray, Curve]] = []
        runs: list[tuple[np.ndarray, Curve]] = []
        later: list[tuple[str, np.ndarray, Fit | None]] = []  # rejections, in working pixels
        # One mapping for all curves' overlay pixels, and one in-range table for all pixels:
        # per-curve calls of these were a third of the time on busy real frames.
        det.curves = _split(view.to_full(np.vstack([cv.pixels for cv in curves])) if curves else np.zeros((0, 2)),
                            [len(cv.pixels) for cv in curves])
        ok_px = self._in_range_mask(table)
        kept_curves = self._simple_filter(curves, det)
        # Only the stretches on the ground in range can ever be fitted (7.2.3), so the costly
        # breakup sees just those (sky, far hills and trees drop out here).
        for run, k in in_range_runs([px for px, _ in kept_curves], ok_px):
            if len(run) < p.min_length_px:
                later.append(("range", run, None))
            else:
                runs.append((run, kept_curves[k][1]))
        # 7.2.2 for all runs at once (level by level on concatenated arrays; same result).
        kept, dropped = break_up_many([r for r, _ in runs], p.breakup_mse, p.breakup_chord, p.min_length_px)
        later += [("breakup", d, None) for d in dropped]
        for (_, cv), segs in zip(runs, kept, strict=True):
            segments += [(seg, cv) for seg in segs]
        cands = []
        for cand in self._fit_segments(segments, table, straight, later):
            if cand.fit.strength < p.min_confidence:
                later.append(("confidence", cand.seg, cand.fit))
            else:
                cands.append(cand)
        if p.pair_width > 0:
            cands = self._pair_stripes(cands, table, grads)
        for cand in cands:
            fit = cand.fit
            if predicted and self._expectation_error(fit, predicted) > p.expect_cutoff:
                later.append(("expectation", cand.seg, fit))
                continue
            fits.append(fit)
        det.fits = self._dedupe(fits)
        # Without the Road Tracker's context the same terms use the prior lane width: measured on
        # hal.sim's plumbrook (a weak case), the context-less lines reached 0.81 (false ones 0.59,
        # 0.82 in a live session) against 0.41 / 0.19 with a context; with the prior, as with it.
        width, lanes = (ctx.lane_width, ctx.num_lanes) if ctx is not None else (p.default_lane_width, p.default_lanes)
        if width > 0 and (p.w_lane > 0 or p.w_exterior > 0):
            det.fits = self._context_confidence(det.fits, width, lanes)
        # The overlay's full-frame pixels of everything removed, mapped in one call.
        if later:
            full = _split(view.to_full(np.vstack([px for _, px, _ in later])), [len(px) for _, px, _ in later])
            det.rejected += [Rejected(why, f, fit) for (why, _, fit), f in zip(later, full, strict=True)]
        return det

    def _simple_filter(self, curves: list[Curve], det: Detection) -> list[tuple[np.ndarray, Curve]]:
        """7.2.1 (rejections go to `det`), thin closed curves taken as their centre lines:
        (pixels, curve) of each kept curve, in curve order."""
        p = self.p
        kept: list[tuple[np.ndarray, Curve]] = []
        for cv, full in zip(curves, det.curves, strict=True):
            # Closed curves are kept whatever their length or strength (curbs).
            if not cv.closed and (len(cv.pixels) < p.min_length_px or cv.strength < p.min_strength):
                det.rejected.append(Rejected("simple", full))
                continue
            kept.append((cv.pixels, cv))
        if p.thin_closed_px > 0:
            loops = [k for k, (_, cv) in enumerate(kept) if cv.closed]
            centres = thin_centrelines([kept[k][0] for k in loops], p.thin_closed_px)
            for k, centre in zip(loops, centres, strict=True):
                if centre is not None:
                    kept[k] = (centre, kept[k][1])
        return kept

    def _in_range_mask(self, table: GroundTable) -> np.ndarray:
        """(h, w) bool: working pixels whose ground lies in near..far and within half_width."""
        if self._mask_for is not table:
            p = self.p
            h, w = table.shape
            self._mask = in_range(table.xy.reshape(-1, 2), p.near, p.far, p.half_width).reshape(h, w)
            self._mask_for = table
        return self._mask

    def _fit_segments(self, segments: list[tuple[np.ndarray, Curve]], table: GroundTable, straight: bool,
                      later: list[tuple[str, np.ndarray, Fit | None]]) -> list[Candidate]:
        """7.2.3 and 7.3 for every segment at once: local fit, mse cutoff, confidence, valid
        length. Segments are in-range runs, so every pixel has ground coordinates."""
        p = self.p
        if not segments:
            return []
        lens = [len(seg) for seg, _ in segments]
        xy_all = table.lookup(np.vstack([seg for seg, _ in segments]))
        xys = _split(xy_all, lens)
        heads = offsets(lens)
        first, last = take_rows(xy_all, heads), take_rows(xy_all, heads + np.array(lens) - 1)
        length = np.hypot(*(last - first).T)
        orders = np.where(straight | (length < p.short_length), 1, 2)
        coeffs, mse, ok = batch_fit_x_of_y(xys, orders)
        # Per-segment values as Python floats up front: numpy scalars cost more per use.
        y = xy_all[:, 1]
        starts, fars = np.minimum.reduceat(y, heads).tolist(), np.maximum.reduceat(y, heads).tolist()
        ends = [max(f, e) for f, e in zip(first[:, 1].tolist(), last[:, 1].tolist(), strict=True)]
        rows = zip(segments, xys, lens, coeffs.tolist(), mse.tolist(), ok.tolist(), starts, fars, ends, strict=True)
        out: list[Candidate] = []
        for (seg, cv), xy, n, co, err, good, start, far, end in rows:
            if n < 3 or not good:  # across the road: no spread in y
                later.append(("range", seg, None))
                continue
            # 7.3: the valid length is the distance to the farther endpoint (the farthest point
            # of a closed curve, whose endpoints coincide).
            fit = self._make_fit(co, cv.strength, start, far, far if cv.closed else end)
            if err > p.fit_mse:
                later.append(("fit_mse", seg, fit))
                continue
            out.append(Candidate(fit, xy, seg, cv.plane, far))
        return out

    def _confidence(self, strength: float, start: float, far: float) -> float:
        """7.3: weighted strength and length, minus the nearness penalty, clamped to 0..1."""
        p = self.p
        conf = (p.w_strength * strength + p.w_length * min(1.0, (far - start) / p.length_norm)
                - p.w_near * min(1.0, max(0.0, start - p.near_free) / p.near_norm))
        return max(0.0, min(1.0, float(conf)))

    def _make_fit(self, coeffs: list[float], strength: float, start: float, far: float, valid: float) -> Fit:
        a, b, c = coeffs
        return Fit(a=a, b=b, c=c, valid_length=valid, start=start, strength=self._confidence(strength, start, far),
                   sources=self._sources, kind=LineKind.EDGE)

    def _rising(self, cands: list[Candidate], table: GroundTable,
                grads: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]) -> np.ndarray:
        """`pairing.rising` of each candidate's pixels in its own plane."""
        if self._xdir_for is not table:
            self._xdir, self._xdir_for = ground_x_direction(table.xy), table
        names = list(grads)
        return rising([c.seg for c in cands], [names.index(c.plane) for c in cands], self._xdir,
                      [g[:2] for g in grads.values()])

    def _pair_stripes(self, cands: list[Candidate], table: GroundTable,
                      grads: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]) -> list[Candidate]:
        """Both edges of a painted stripe -> its centre (see `pairing`): each edge moves half
        the separation to its nearest stripe partner; the twins then fall to `_dedupe`."""
        p = self.p
        if len(cands) < 2:
            return cands
        # Only edges with a clear brightness step across them can be a stripe's side.
        rise = self._rising(cands, table, grads)
        idx = np.flatnonzero(np.abs(rise) >= p.pair_contrast).tolist()
        if len(idx) < 2:
            return cands
        sub = [cands[k] for k in idx]
        s = sample_fits(stack_coeffs([c.fit for c in sub]), np.array([c.fit.start for c in sub]),
                        np.array([c.far for c in sub]), 0.5, p.far)
        i, j, gap, _ = parallel_pairs(s, p.pair_min_width, p.pair_width, p.pair_tolerance, p.pair_overlap,
                                      p.pair_window)
        up = rise[idx]
        # A stripe: brighter going into it at the left edge, darker leaving it at the right (in
        # whichever plane each edge was traced: white paint is bright in both, yellow in red).
        keep = (up[i] > 0) & (up[j] < 0)
        shift = nearest_partner_shift(len(sub), i[keep], j[keep], gap[keep])
        out = list(cands)
        for k, c, d in zip(idx, sub, shift.tolist(), strict=True):
            if d != 0.0:
                f = c.fit
                out[k] = Candidate(_refit(f, c=f.c + d), c.xy + [d, 0.0], c.seg, c.plane, c.far)
        return out

    def _context_confidence(self, fits: list[Fit], lane_width: float, lanes: int) -> list[Fit]:
        """7.3's score less the lane-width and exterior-line terms of `support`."""
        p = self.p
        if not fits:
            return fits
        base = np.array([f.strength for f in fits])
        s = sample_fits(stack_coeffs(fits), np.array([f.start for f in fits]),
                        np.array([f.valid_length for f in fits]), 1.0, p.far)
        exterior, lane = support(s, base >= p.support_min, lane_width, lanes, p.support_tolerance,
                                 p.support_overlap, p.boundary_width, p.lane_tolerance)
        conf = np.clip(base - p.w_lane * ~lane - p.w_exterior * exterior, 0.0, 1.0)
        return [_refit(f, strength=c) for f, c in zip(fits, conf.tolist(), strict=True)]

    def _expectation_error(self, fit: Fit, predicted: list[Fit]) -> float:
        """7.2.4: the smallest A1 difference to a predicted line, out to `expect_distance`."""
        y0 = min(fit.start, self.p.expect_distance - 1.0)
        return min(float(fit_difference(fit.coeffs, q.coeffs, y0, self.p.expect_distance)) for q in predicted)

    def _dedupe(self, fits: list[Fit]) -> list[Fit]:
        """Drop a fit nearly identical to a more confident one (the blue and red planes often
        trace the same edge); both would reach the Road Tracker, which merges them anyway."""
        if self.p.dedupe <= 0 or len(fits) < 2:
            return fits
        fits = sorted(fits, key=lambda f: -f.strength)
        co = stack_coeffs(fits)
        y0 = np.array([f.start for f in fits])[:, None]
        y1 = np.maximum(np.array([f.valid_length for f in fits]), y0[:, 0] + 1.0)[:, None]
        close = difference_matrix(co, co, y0, y1) <= self.p.dedupe  # row i over i's own range
        keep = np.ones(len(fits), bool)
        for i in range(len(fits)):
            if keep[i]:
                keep[i + 1:] &= ~close[i + 1:, i]  # the later, less confident ones near i
        return [f for f, k in zip(fits, keep, strict=True) if k]
