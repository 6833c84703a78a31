"""The LIDAR Road Detector's core (thesis 6.5).

Each scan: local x, y, z of every beam (Appendix B calibration); normalised edges and flat
regions of the range and height profiles give curbs (a height step between flat ground);
reflectivity peaks on flat ground give painted lines, except where the beam meets the ground at
a shallow angle, where intensities read falsely high. Detections are accumulated over time by
moving the older ones with the vehicle's motion (physical state), and 2nd-order fits are made
per cluster of curb points and of paint points. Curbs get curb positions and kind CURB, paint
gets left/right and kind PAINT: the distinction the Road Tracker's line identification uses.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pydantic import Field

from modules.detect_common.lines import Consistency, RansacSettings, ransac_lines
from modules.detect_common.result import Detection
from modules.lanegeom import Fit, LidarCalibration, PoseChange, apply_to_points
from modules.lidar_road.profile import (
    curb_steps,
    flat,
    grazing_angle,
    normalised_range_edges,
    reflectivity_peaks,
)
from topics.messages.lines import LineKind, LinePosition, RoadContext
from topics.messages.sensors import LidarScan
from topics.runtime import FiniteParams


class LidarRoadParams(FiniteParams):
    model_config = {"extra": "forbid"}
    name: str = Field("lidar_road", description="detector name (LineFit.source)")
    window: int = Field(4, ge=1, description="beams each side for edges, flatness and steps")
    flat_tol: float = Field(0.04, gt=0, description="m: height spread of a flat region")
    curb_min: float = Field(0.07, gt=0, description="m: smallest curb step")
    curb_max: float = Field(0.40, gt=0, description="m: largest curb step (taller is an obstacle)")
    road_z_tol: float = Field(0.1, gt=0, description="m: the lower side of a curb is the road, this near z = 0")
    range_edge: float = Field(0.005, ge=0, description="normalised range edge |dr|/r a curb must show")
    paint_ratio: float = Field(1.8, gt=1, description="reflectivity over the local median for paint")
    paint_window: int = Field(10, ge=2, description="beams each side for the reflectivity median")
    paint_min: float = Field(0.05, gt=0, description="m: narrowest paint stripe")
    paint_max: float = Field(0.45, gt=0, description="m: widest paint stripe")
    min_grazing: float = Field(6.0, ge=0, description="deg: reflectivity peaks at shallower beams are false")
    half_width: float = Field(10.0, gt=0, description="m: detections farther to the side are ignored")
    memory: float = Field(10.0, gt=0, description="m: accumulated detections this far behind are dropped (longer bends fits in turns)")
    max_scans: int = Field(400, ge=1, description="accumulated detections older than this many scans are dropped")
    ahead: float = Field(80.0, gt=0, description="m: accumulated detections farther ahead (or to the side than "
                         "half_width) are dropped: the LMS291 reaches 80 m, so only a wrong motion puts "
                         "one there (a glitched scan stamp moved points 1.8e9 m ahead, into a fit)")
    cluster_gap: float = Field(0.6, gt=0, description="m: lateral gap that separates two lines' points")
    min_span: float = Field(2.0, gt=0, description="m of road a cluster must cover before it is fitted")
    short_span: float = Field(4.0, gt=0, description="m: clusters covering less get 1st-order fits (cf. 7.2.3)")
    ransac: RansacSettings = Field(default_factory=lambda: RansacSettings(cutoff_near=0.12, cutoff_far=0.12,
                                                                          min_points=10, count_norm=40, max_a=0.05))
    consistency_weight: float = Field(0.3, ge=0, le=1, description="share of confidence earned by agreeing with the last scan")
    paint_alone: float = Field(0.5, ge=0, le=1, description="paint confidence factor when no curb is seen (6.5: "
                               "much less reliable without curbs)")
    seed: int = Field(0, ge=0, description="random seed of the RANSAC draws")


@dataclass(frozen=True, slots=True)
class ScanFeatures:
    curbs: np.ndarray  # (n, 2) local x, y
    paint: np.ndarray  # (m, 2)
    false_paint: np.ndarray  # (k, 2) reflectivity peaks dropped for their grazing angle


class LidarRoad:
    """Stateful (the accumulated detections) but pure: motion comes in as a PoseChange."""

    def __init__(self, params: LidarRoadParams | None = None) -> None:
        self.p = params or LidarRoadParams()
        self.rng = np.random.default_rng(self.p.seed)
        self.consistency = Consistency(self.p.consistency_weight, 0.3, far=10.0)
        self.points = np.zeros((0, 2))
        self.kinds = np.zeros(0, dtype=np.int8)  # 0 curb, 1 paint
        self.ages = np.zeros(0, dtype=np.int32)
        self.false_paint = np.zeros((0, 2))

    def clear(self) -> None:
        """Forget the accumulated detections (a gap in the scans, an unknown motion)."""
        self.points = np.zeros((0, 2))
        self.kinds = np.zeros(0, dtype=np.int8)
        self.ages = np.zeros(0, dtype=np.int32)

    def features(self, scan: LidarScan, cal: LidarCalibration) -> ScanFeatures:
        p = self.p
        r = np.where(np.asarray(scan.flags) == 0, np.asarray(scan.ranges, dtype=float), np.nan)
        xyz = cal.scan_to_local(r, scan.start_angle, scan.resolution)
        edges = normalised_range_edges(r)
        curbs = curb_steps(xyz, p.window, p.curb_min, p.curb_max, p.flat_tol, edges, p.range_edge, p.road_z_tol)
        is_flat = flat(xyz[:, 2], max(1, p.window // 2), p.flat_tol)
        peaks = reflectivity_peaks(np.asarray(scan.reflectivity), xyz, p.paint_window, p.paint_ratio,
                                   p.paint_min, p.paint_max, is_flat)
        graze = grazing_angle(xyz, cal.mount.position)
        ok_peak = graze[peaks] >= p.min_grazing if peaks.size else np.zeros(0, bool)
        return ScanFeatures(xyz[curbs, :2], xyz[peaks[ok_peak], :2], xyz[peaks[~ok_peak], :2])

    def detect(self, scan: LidarScan, cal: LidarCalibration, ctx: RoadContext | None = None,
               motion: PoseChange | None = None) -> Detection:
        """One scan in; the lines fitted to everything accumulated so far out."""
        self.add(scan, cal, motion)
        return self.fit()

    def add(self, scan: LidarScan, cal: LidarCalibration, motion: PoseChange | None = None) -> ScanFeatures:
        """Accumulate one scan's detections; `motion` is the vehicle's move since the last scan."""
        p = self.p
        if motion is not None and len(self.points):
            if not all(np.isfinite((motion.dx, motion.dy, motion.dheading))):
                self.clear()  # where the old detections are now is unknown (thesis 6.5)
            else:
                self.points = apply_to_points(motion, self.points)
        self.ages += 1
        f = self.features(scan, cal)
        new = np.vstack([f.curbs, f.paint])
        kinds = np.r_[np.zeros(len(f.curbs), np.int8), np.ones(len(f.paint), np.int8)]
        keep = np.abs(new[:, 0]) <= p.half_width
        self.points = np.vstack([self.points, new[keep]])
        self.kinds = np.r_[self.kinds, kinds[keep]]
        self.ages = np.r_[self.ages, np.zeros(int(keep.sum()), np.int32)]
        pts = self.points
        alive = ((pts[:, 1] >= -p.memory) & (pts[:, 1] <= p.ahead) & (np.abs(pts[:, 0]) <= p.half_width)
                 & (self.ages <= p.max_scans))
        self.points, self.kinds, self.ages = self.points[alive], self.kinds[alive], self.ages[alive]
        self.false_paint = f.false_paint
        return f

    def fit(self) -> Detection:
        """2nd-order fits per cluster of accumulated curb points and of paint points."""
        det = Detection()
        fits: list[Fit] = []
        for kind in (0, 1):
            pts = self.points[self.kinds == kind]
            for cluster in _clusters(pts, self.p.cluster_gap):
                fits += self._fit_cluster(cluster, kind)
        if not any(f.kind is LineKind.CURB for f in fits):
            fits = [replace(f, strength=f.strength * self.p.paint_alone) for f in fits]
        det.fits = self.consistency.apply(fits)
        return det

    def _fit_cluster(self, pts: np.ndarray, kind: int) -> list[Fit]:
        span = float(np.ptp(pts[:, 1])) if len(pts) else 0.0
        if span < self.p.min_span:
            return []  # too little road covered yet: a fit would be extrapolation
        settings = self.p.ransac if span >= self.p.short_span else self.p.ransac.model_copy(update={"order": 1})
        found = ransac_lines(pts, settings, 1, self.rng, source=self.p.name)
        out = []
        for fl in found:
            left = float(np.median(pts[fl.inlier_mask, 0])) < 0  # the side its points lie on
            if kind == 0:
                pos, k = (LinePosition.LEFT_CURB if left else LinePosition.RIGHT_CURB), LineKind.CURB
            else:
                pos, k = (LinePosition.LEFT if left else LinePosition.RIGHT), LineKind.PAINT
            # Valid length: the farthest point measured; the fit holds from behind the vehicle.
            fit = replace(fl.fit, position=pos, kind=k, valid_length=max(0.0, fl.fit.valid_length))
            out.append(fit)
        return out

    def reset(self) -> None:
        self.points = np.zeros((0, 2))
        self.kinds = np.zeros(0, dtype=np.int8)
        self.ages = np.zeros(0, dtype=np.int32)
        self.consistency.reset()


def _clusters(pts: np.ndarray, gap: float) -> list[np.ndarray]:
    """Groups of points separated by more than `gap` m in x (lines run along y)."""
    if len(pts) == 0:
        return []
    order = np.argsort(pts[:, 0])
    xs = pts[order, 0]
    cuts = np.flatnonzero(np.diff(xs) > gap) + 1
    return [pts[idx] for idx in np.split(order, cuts)]


#: A stamp that goes back, or jumps more than this, is no known motion (a device clock
#: glitch, a gap): the accumulated memory starts again (dead-reckoning over such a jump once
#: moved it by speed * 1.8e9 s).
MAX_SCAN_GAP_S = 1.0


def scan_step(last_stamp: int | None, stamp: int,
              state: tuple[float, float] | None) -> tuple[PoseChange | None, bool]:
    """The move since the last scan (None: none known) and whether to clear the memory first,
    from the two scans' stamps (ns) and the newest (speed m/s, yaw rate deg/s), if any.

    One rule for the live node and `dexlaunch detect` on a log, so both give the same lines.
    """
    if last_stamp is None:
        return None, False
    dt = (stamp - last_stamp) * 1e-9
    if not 0.0 < dt <= MAX_SCAN_GAP_S:
        return None, True
    return (None if state is None else motion_between(state[0], state[1], dt)), False


def motion_between(speed: float, yaw_rate_deg: float, dt: float) -> PoseChange:
    """The vehicle's pose change over dt at constant speed (m/s) and yaw rate (deg/s, clockwise):
    an arc in the old local frame (Appendix C)."""
    dpsi = np.radians(yaw_rate_deg) * dt
    dist = speed * dt
    if abs(dpsi) < 1e-9:
        return PoseChange(0.0, dist, 0.0)
    radius = dist / dpsi
    return PoseChange(dx=float(radius * (1 - np.cos(dpsi))), dy=float(radius * np.sin(dpsi)), dheading=float(dpsi))
