"""Detections scored against the simulated world's true lines (issue 9 acceptance): the
truth a detector should find, in the vehicle's local frame, and a running score of its reports
(lateral error of true detections, false lines, confidence). Shared by the offline drives
(tests/detectors/simdrive.py), the live session's world node (hal.sim.world_node) and
`dexlaunch eval` of a recorded run, so all three score the same way.
"""

from __future__ import annotations

import bisect

import numpy as np

from hal.sim.ground import GroundRaster, paint_lines
from hal.sim.world import World, right_normals, smooth_noise
from modules.lanegeom import Fit
from modules.lanegeom.fit import from_line_fit
from topics.messages import LineReport, TruePose

# They find where the pavement ends (kind road_edge).
REGION_DETECTORS = ("color_roadbed", "texture_road", "side_camera")


def true_polylines(world: World) -> list[np.ndarray]:
    """Every painted stripe's centre and every lane's two edges, (n, 2) east/north."""
    lines = [p.points for p in paint_lines(world)]
    for lane in world.lanes.values():
        lines += list(lane.edges())
    return lines


def pavement_edges(world: World, ground: GroundRaster) -> list[np.ndarray]:
    """Each lane's outer edges where the pavement visibly ends, (n, 2) east/north.

    hal.sim draws an overgrown road (plumbrook, beachwood) narrower than its lanes, its edge
    moved in by a smooth `edge_ragged` profile and wandering with blotchy creeping grass
    (hal/sim/ground.py `_road`, `_stripe`). The ground's reflectivity raster carries the road
    mask without the colour grain, so along each edge point's normal (1 m either side) the
    visible edge is the span's start plus how much of it is road (each sample's share from
    shoulder to road reflectivity). That edge, not the lane's, is what the region detectors
    (6.2-6.4) see. Where the span shows no edge (all road at a junction, or a lane the ground
    raster leaves out), the drawn profile stands in. Inner edges (between lanes) stay the lane
    edges.
    """
    out = []
    offs = np.arange(-1.0, 1.0, 0.02) + 0.01
    for lane in world.lanes.values():
        pre = lane.preset
        r_in, r_out = float(pre.road.reflectivity), float(pre.shoulder.reflectivity)
        n = right_normals(lane.points)
        left, right = lane.edges()
        seed = lane.id.a * 1000 + lane.id.b
        drawn = -pre.edge_ragged * (0.5 + 0.5 * smooth_noise(lane.curve.s, 9.0, seed)) * (
            0.6 + 0.4 * smooth_noise(lane.curve.s, 2.3, seed + 1))
        for edge, inner, outward in ((left, lane.left_inner, -n), (right, lane.right_inner, n)):
            if pre.edge_ragged <= 0 or abs(r_in - r_out) < 5:
                out.append(edge)
                continue
            pts = edge[:, None, :] + outward[:, None, :] * offs[None, :, None]
            refl = _bilinear(ground, pts.reshape(-1, 2)).reshape(len(edge), len(offs))
            share = np.clip((refl - r_out) / (r_in - r_out), 0.0, 1.0)
            # Road from 1 m inside: the visible edge lies `sum(share) * step` from there.
            road = share.sum(axis=1) * 0.02
            move = np.where((road > 0.1) & (road < 1.9), road - 1.0, drawn)
            move = np.where(inner, 0.0, move)
            out.append(edge + outward * move[:, None])
    return out


def _bilinear(ground: GroundRaster, en: np.ndarray) -> np.ndarray:
    """The reflectivity raster at (n, 2) east/north points, bilinear."""
    c = ground.geometry.to_cells(en)
    img = ground.reflectivity.astype(np.float32)
    x = np.clip(c[:, 0], 0, img.shape[1] - 1.001)
    y = np.clip(c[:, 1], 0, img.shape[0] - 1.001)
    x0, y0 = x.astype(int), y.astype(int)
    fx, fy = x - x0, y - y0
    return ((img[y0, x0] * (1 - fx) + img[y0, x0 + 1] * fx) * (1 - fy)
            + (img[y0 + 1, x0] * (1 - fx) + img[y0 + 1, x0 + 1] * fx) * fy)


def truth_for(detector: str, world: World, ground: GroundRaster) -> list[np.ndarray]:
    """Paint and lane edges; for the road-region detectors the pavement's edges instead of the
    lanes' (inner lane edges are the same in both)."""
    if detector in REGION_DETECTORS:
        return [p.points for p in paint_lines(world)] + pavement_edges(world, ground)
    return true_polylines(world)


def to_local(en: np.ndarray, east: float, north: float, heading_deg: float) -> np.ndarray:
    h = np.radians(heading_deg)
    d = en - np.array([east, north])
    fwd = np.array([np.sin(h), np.cos(h)])
    right = np.array([np.cos(h), -np.sin(h)])
    return np.column_stack([d @ right, d @ fwd])


def polyline_distance(pts: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance of each point to a polyline (nearest segment)."""
    return polyline_distances(pts, [line])[:, 0]


def polyline_distances(pts: np.ndarray, lines: list[np.ndarray]) -> np.ndarray:
    """(points, lines): each point's distance to each polyline (of 2 or more points), all
    segments in one pass (per-line calls were most of a live report's 1.4 ms)."""
    a = np.vstack([ln[:-1] for ln in lines])
    ab = np.vstack([ln[1:] for ln in lines]) - a
    starts = np.cumsum([0] + [len(ln) - 1 for ln in lines[:-1]])
    t = np.clip(np.einsum("psk,sk->ps", pts[:, None, :] - a[None], ab) / np.maximum((ab**2).sum(1), 1e-12), 0, 1)
    proj = a[None] + t[..., None] * ab[None]
    return np.minimum.reduceat(np.sqrt(((pts[:, None, :] - proj) ** 2).sum(-1)), starts, axis=1)


class Score:
    def __init__(self, near: float = 5.0, far: float = 20.0) -> None:
        self.near, self.far = near, far
        self.errors: list[float] = []
        self.conf: list[float] = []
        self.false_conf: list[float] = []
        self.frames = 0
        self.matched_frames = 0

    def add(self, fits: list[Fit], truth_local: list[np.ndarray]) -> None:
        """Score one frame's fits against the true polylines (local frame)."""
        if not truth_local:
            self.add_stacked(fits, np.zeros((0, 2)), [])
            return
        self.add_stacked(fits, np.vstack(truth_local), [len(ln) for ln in truth_local])

    def add_stacked(self, fits: list[Fit], pts: np.ndarray, lengths: list[int]) -> None:
        """`add` with the polylines given as one (n, 2) array of all their points, in order,
        and each polyline's point count."""
        self.frames += 1
        lines: list[np.ndarray] = []
        if lengths:  # each line's points near the window, in order (one mask for all lines)
            keep = (pts[:, 1] > self.near - 15) & (pts[:, 1] < self.far + 15) & (np.abs(pts[:, 0]) < 30)
            ids = np.repeat(np.arange(len(lengths)), lengths)[keep]
            counts = np.bincount(ids, minlength=len(lengths))
            pieces = np.split(pts[keep], np.cumsum(counts)[:-1])
            lines = [ln for ln, n in zip(pieces, counts, strict=True) if n >= 2]
        matched = False
        for f in fits:
            self.conf.append(f.strength)
            y = np.arange(max(self.near, f.start), min(self.far, f.valid_length) + 1e-9, 1.0)
            if y.size == 0 or not lines:
                continue
            pts = np.column_stack([f.x_at(y), y])
            each = polyline_distances(pts, lines)
            dist = each[:, int(np.argmin(each.mean(axis=0)))]  # the nearest line on average
            if float(dist.max()) > 0.5:
                self.false_conf.append(f.strength)
            else:
                self.errors += dist.tolist()
                matched = True
        self.matched_frames += matched

    def summary(self) -> dict:
        e, c = np.asarray(self.errors), np.asarray(self.conf)
        q = lambda a, p: round(float(np.percentile(a, p)), 3) if a.size else None  # noqa: E731
        return {"frames": self.frames, "median_m": q(e, 50), "p95_m": q(e, 95),
                "false_per_frame": round(len(self.false_conf) / max(self.frames, 1), 3),
                "frames_with_a_true_line": round(self.matched_frames / max(self.frames, 1), 3),
                "confidence": {"p50": q(c, 50), "p90": q(c, 90), "max": q(c, 100)},
                "false_confidence": {"p50": q(np.asarray(self.false_conf), 50),
                                     "max": q(np.asarray(self.false_conf), 100)}}


def score_window(detector: str) -> tuple[float, float]:
    """The distances (m ahead of the vehicle) a detector is scored over: 5-20 m (the issue's
    goal) for the front cameras, 0-8 m for a side camera's short view, -5-7 m for the LIDAR's
    accumulated scans."""
    return {"side_camera": (0.0, 8.0), "lidar_road": (-5.0, 7.0)}.get(detector, (5.0, 20.0))


class LiveScores:
    """A session's detector reports, each scored against the truth at its capture pose: the
    newest true pose up to the report's stamp (the pose a simulated camera rendered the frame
    from; it stamps the frame when it renders it).

    One score per (detector, camera or LIDAR id): two Rake Edge modules on two cameras are two
    rows. `report` scores a report at its pose from `poses`, the caller's list of true poses in
    stamp order (a live caller keeps appending to it); `add` scores a report at a given pose."""

    def __init__(self, world: World, ground: GroundRaster | None, poses: list[TruePose]) -> None:
        """`ground` is needed only to score the region detectors (their truth is the visible
        pavement edge)."""
        self.world, self.ground, self.poses = world, ground, poses
        self._truth: dict[str, tuple[np.ndarray, list[int]]] = {}  # all points, each line's count
        self.scores: dict[tuple[str, str], Score] = {}

    def report(self, report: LineReport) -> bool:
        """Score `report` at its pose; False when no pose is that old (it is not counted)."""
        i = bisect.bisect_right(self.poses, report.stamp, key=lambda p: p.stamp) - 1
        if i < 0:
            return False
        pose = self.poses[i]
        en = self.world.frame.to_en(pose.latitude, pose.longitude).reshape(2)
        self.add(report, float(en[0]), float(en[1]), pose.heading)
        return True

    def add(self, report: LineReport, east: float, north: float, heading: float) -> None:
        det = report.source
        if det not in self._truth:
            if self.ground is None and det in REGION_DETECTORS:
                raise ValueError(f"scoring {det} needs the ground raster (its truth is the pavement edge)")
            lines = (truth_for(det, self.world, self.ground) if self.ground is not None
                     else true_polylines(self.world))
            self._truth[det] = (np.vstack(lines), [len(ln) for ln in lines])
        key = (det, report.camera)
        if key not in self.scores:
            self.scores[key] = Score(*score_window(det))
        points, lengths = self._truth[det]
        local = to_local(points, east, north, heading)  # one transform for all lines
        self.scores[key].add_stacked([from_line_fit(f) for f in report.fits], local, lengths)

    def summary(self) -> dict[str, dict]:
        return {f"{det}@{cam}": s.summary() for (det, cam), s in sorted(self.scores.items())}


def scores_text(summary: dict[str, dict]) -> list[str]:
    """One line per detector, as a person reads it."""
    def cm(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.0f}"

    out = []
    for name, s in summary.items():
        out.append(f"DETECTOR {name}: {s['frames']} reports; true lines in {100 * s['frames_with_a_true_line']:.0f} %, "
                   f"lateral error median {cm(s['median_m'])} cm, p95 {cm(s['p95_m'])} cm; "
                   f"{s['false_per_frame']:.2f} false lines a report; confidence max {s['confidence']['max']}")
    return out
