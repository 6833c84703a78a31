"""Rendered frames put the paint where the true lane lines project through the calibration
(issue 8 acceptance: within 1 px at 5-30 m, for every preset that has paint)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from hal.sim.ground import GroundBuilder, paint_lines
from hal.sim.raised import raised_quads
from hal.sim.render import CameraRenderer, vehicle_to_world
from hal.sim.rig import cameras
from tests.sim.worlds import straight_world

PAINTED = ["nqe", "plumbrook"]
FRONT = ["front_left", "front_center", "front_right"]


def _to_vehicle(en: np.ndarray, pose: tuple[float, float, float]) -> np.ndarray:
    inv = np.linalg.inv(vehicle_to_world(*pose))
    return (np.column_stack([en, np.ones(len(en))]) @ inv.T)[:, :2]


def _gray(bgr: tuple[int, int, int]) -> float:
    return float(cv2.cvtColor(np.uint8([[bgr]]), cv2.COLOR_BGR2GRAY)[0, 0])


def _edge_crossing(row: np.ndarray, i0: float, ramp: float, road: float, paint: float) -> float | None:
    """Sub-pixel crossing of the level halfway between road and paint near column i0. A
    bilinearly sampled edge ramps over up to two ground cells (`ramp` px each)."""
    mid = (road + paint) / 2
    r = int(np.ceil(ramp)) + 1
    c = int(round(i0))
    if c - r < 0 or c + r + 1 >= len(row):
        return None
    seg = np.arange(c - r, c + r + 1)
    vals = row[seg]
    hits = [float(seg[k] + (mid - vals[k]) / (vals[k + 1] - vals[k])) for k in range(len(seg) - 1)
            if (vals[k] - mid) * (vals[k + 1] - mid) <= 0 and vals[k] != vals[k + 1]]
    return min(hits, key=lambda x: abs(x - i0)) if hits else None


def _edge_errors(world, ground, known_levels: bool) -> np.ndarray:
    """Measured minus projected column of every paint edge row 5-30 m ahead, in the three
    forward cameras. `known_levels`: flat-shaded ground, the road and paint grey levels are
    the surfaces' colours; otherwise they are read beside the edge and at the stripe centre."""
    lines = paint_lines(world)
    assert lines, "this preset has paint"
    pose = world.start_pose()
    road_known = _gray(world.lanes[world.pieces[0].lane].preset.road.color)
    raised = raised_quads(world)
    errors: list[float] = []
    for cam_id in FRONT:
        rig = cameras(world.scenario)[cam_id]
        r = CameraRenderer(rig, ground, world.scenario.lighting, 1, auto_exposure=False, noise=False,
                           raised=raised)  # as the sim: cameras render, curbs and barriers included
        gray = cv2.cvtColor(r.render_clean(*pose), cv2.COLOR_BGR2GRAY).astype(np.float64)
        for line in lines:
            d = np.gradient(line.points, axis=0)
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            normal = np.column_stack([d[:, 1], -d[:, 0]])
            for side in (-1.0, 1.0):
                edge = _to_vehicle(line.points + side * normal * line.width / 2, pose)
                ahead = edge[:, 1] - rig.mount.y
                keep = (ahead >= 5.0) & (ahead <= 30.0)
                if keep.sum() < 2:
                    continue
                ij = r.calibration.ground_to_image(edge[keep])
                centre = r.calibration.ground_to_image(_to_vehicle(line.points, pose)[keep])
                # Pixels per ground cell across the line here: how wide the edge's ramp is.
                shifted = r.calibration.ground_to_image(edge[keep] + np.array([ground.geometry.res, 0.0]))
                ok = np.all(np.isfinite(ij), axis=1) & (ij[:, 0] > 10) & (ij[:, 0] < 630)
                if ok.sum() < 2:
                    continue
                cell_px = np.abs(shifted[:, 0] - ij[:, 0])[ok]
                ij, centre = ij[ok], centre[ok]
                order = np.argsort(ij[:, 1])
                js = np.arange(max(0, int(np.ceil(ij[order[0], 1])) + 2), min(479, int(np.floor(ij[order[-1], 1])) - 2))
                for j in js:
                    i_pred = float(np.interp(j, ij[order, 1], ij[order, 0]))
                    i_mid = float(np.interp(j, centre[order, 1], centre[order, 0]))
                    ramp = float(np.interp(j, ij[order, 1], cell_px[order]))
                    if abs(i_mid - i_pred) < ramp:  # the two edges' ramps would overlap
                        continue
                    if known_levels:
                        road, paint = road_known, _gray(line.surface.color)
                    else:
                        out = int(np.sign(i_pred - i_mid))
                        c, k0 = int(round(i_pred)), int(np.ceil(ramp)) + 2
                        idx = [c + out * k for k in range(k0, k0 + 4)]
                        if min(idx) < 0 or max(idx) >= gray.shape[1]:
                            continue
                        road, paint = float(np.median(gray[j, idx])), float(gray[j, int(round(i_mid))])
                    got = _edge_crossing(gray[j], i_pred, ramp, road, paint)
                    if got is not None:
                        errors.append(got - i_pred)
    return np.abs(np.asarray(errors))


@pytest.mark.parametrize("preset", PAINTED)
def test_paint_edges_land_on_projected_lines(tmp_path: Path, preset: str) -> None:
    """Flat-shaded ground: the geometry alone, to a fraction of a pixel."""
    world = straight_world(tmp_path, preset, start={"s": 10.0}, lighting={"shadow_depth": 0.0})
    errors = _edge_errors(world, GroundBuilder(world, textured=False).build(), known_levels=True)
    print(f"{preset}: {len(errors)} edges, median {np.median(errors):.3f} px, max {errors.max():.3f} px")
    assert len(errors) > 60, f"too few edge measurements ({len(errors)})"
    assert errors.max() < 1.0, f"{preset}: worst paint edge {errors.max():.2f} px off"


@pytest.mark.parametrize("preset", PAINTED)
def test_textured_paint_edges_stay_on_the_lines(tmp_path: Path, preset: str) -> None:
    """With the preset's texture the grain jitters each edge by up to about 1 cm; the edges
    still sit on the lines (measured median ~0.37 px, 95th percentile ~1.1 px)."""
    world = straight_world(tmp_path, preset, start={"s": 10.0}, lighting={"shadow_depth": 0.0})
    errors = _edge_errors(world, GroundBuilder(world).build(), known_levels=False)
    print(f"{preset} textured: median {np.median(errors):.3f} px, p95 {np.percentile(errors, 95):.3f} px")
    assert len(errors) > 60
    assert np.median(errors) < 0.6 and np.percentile(errors, 95) < 1.6


@pytest.mark.parametrize("preset", PAINTED)
def test_narrow_far_stripes_are_centred_on_lines(tmp_path: Path, preset: str) -> None:
    """Where a stripe is only a few pixels wide (far away), its brightness centroid sits on the
    projected line centre."""
    world = straight_world(tmp_path, preset, start={"s": 10.0}, lighting={"shadow_depth": 0.0})
    ground = GroundBuilder(world, textured=False).build()
    pose = world.start_pose()
    rig = cameras(world.scenario)["front_center"]
    r = CameraRenderer(rig, ground, world.scenario.lighting, 1, auto_exposure=False, noise=False)
    gray = cv2.cvtColor(r.render_clean(*pose), cv2.COLOR_BGR2GRAY).astype(np.float64)
    errors = []
    for line in paint_lines(world):
        v = _to_vehicle(line.points, pose)
        ahead = v[:, 1] - rig.mount.y
        keep = (ahead >= 15.0) & (ahead <= 30.0)
        if keep.sum() < 2:
            continue
        ij = r.calibration.ground_to_image(v[keep])
        order = np.argsort(ij[:, 1])
        for j in range(max(0, int(np.ceil(ij[order[0], 1])) + 2), min(479, int(np.floor(ij[order[-1], 1])) - 2)):
            i = float(np.interp(j, ij[order, 1], ij[order, 0]))
            c = int(round(i))
            if c < 8 or c > 631:
                continue
            win = gray[j, c - 6: c + 7]
            base = np.median(np.r_[gray[j, c - 9: c - 6], gray[j, c + 7: c + 10]])
            w = np.clip(win - base, 0, None)
            if w.sum() < 60:
                continue
            errors.append(float((np.arange(c - 6, c + 7) * w).sum() / w.sum()) - i)
    errors_a = np.abs(np.asarray(errors))
    print(f"{preset}: {len(errors_a)} stripe rows, max {errors_a.max():.3f} px")
    assert len(errors_a) > 8, f"too few stripe measurements ({len(errors_a)})"
    assert errors_a.max() < 1.0, f"{preset}: worst stripe centre {errors_a.max():.2f} px off"
