"""Scoring: lateral error against the true lane centre, the share of time in lane, the plot,
and `dexlaunch eval` on real MCAP and JSON run files (issue 8; thesis Figure 28)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from hal.sim.evaluate import score_poses
from hal.sim.plot import plot_score
from hal.sim.poselog import LogError, read_true_poses, write_json, write_mcap
from tests.conftest import REPO
from tests.sim.worlds import straight_world
from topics.messages import TruePose


def _poses(world, offsets: np.ndarray, dt: float = 0.1) -> list[TruePose]:
    """Poses along the northbound lane at the given lateral offsets (+ right)."""
    lane = world.lanes[(1, 1)]
    x0 = float(lane.points[:, 0].mean())
    out = []
    for k, off in enumerate(offsets):
        north = -50.0 + k * dt * 10.0
        lat, lon = world.to_latlon(np.array([[x0 + off, north]]))
        out.append(TruePose(stamp=10**9 + int(k * dt * 1e9), x=x0 + off, y=north, heading=0.0,
                            latitude=float(lat[0]), longitude=float(lon[0])))
    return out


def test_error_and_time_in_lane(tmp_path: Path) -> None:
    world = straight_world(tmp_path, "plumbrook", lane_width=3.0)
    offsets = np.r_[np.full(50, 0.3), np.full(50, -0.9)]  # 0.3 m is inside, 0.9 m is out (limit 0.5)
    score = score_poses(world, _poses(world, offsets)[::-1][::-1])
    assert np.allclose(score.error, offsets, atol=0.01)
    assert score.fraction_in_lane == pytest.approx(0.5, abs=0.011)
    assert score.threshold_lanes == pytest.approx((1.5 - 1.0) / 3.0)
    assert score.first_exit_s == pytest.approx(5.0)
    assert score.mean_abs_error_lanes == pytest.approx(0.6 / 3.0, abs=0.005)
    img = plot_score(score, "t")
    assert img.shape == (420, 900, 3) and (img[..., 2] > 200).any()


def test_order_does_not_matter_and_empty_is_an_error(tmp_path: Path) -> None:
    world = straight_world(tmp_path, "plumbrook")
    poses = _poses(world, np.linspace(-1, 1, 30))
    a = score_poses(world, poses)
    b = score_poses(world, poses[::-1])
    assert np.allclose(a.error, b.error)
    with pytest.raises(ValueError, match="no poses"):
        score_poses(world, [])


def test_dexlaunch_eval_reads_mcap_and_json(tmp_path: Path) -> None:
    world = straight_world(tmp_path, "plumbrook")
    scen = tmp_path / "s.yaml"
    scen.write_text(f"name: s\nrndf: {tmp_path / 'straight.rndf'}\npreset: plumbrook\n"
                    "route: {lanes: ['1.1']}\nlane_width: 3.6\n")
    poses = _poses(world, np.r_[np.zeros(20), np.full(20, 1.2)])
    mc, js = tmp_path / "run.mcap", tmp_path / "run.json"
    write_mcap(mc, {"dex/truth/pose": poses})
    write_json(js, poses)
    assert [p.stamp for p in read_true_poses(mc)] == [p.stamp for p in poses]
    for log in (mc, js):
        r = subprocess.run([sys.executable, "-m", "dexlaunch", "eval", str(log), "--scenario", str(scen)],
                           capture_output=True, text=True, timeout=60, cwd=REPO)
        assert r.returncode == 0, r.stderr
        card = json.loads(r.stdout)
        assert card["fraction_in_lane"] == pytest.approx(0.5, abs=0.03)
        png = cv2.imread(card["plot"])
        assert png is not None and png.shape[1] == 900
        assert json.loads(log.with_suffix(".eval.json").read_text())["samples"] == 40


def test_bad_logs_are_reported(tmp_path: Path) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(LogError, match="junk.mcap"):
        read_true_poses(junk)
    empty = tmp_path / "empty.mcap"
    write_mcap(empty, {"dex/other": []})
    with pytest.raises(LogError, match="no dex/truth/pose"):
        read_true_poses(empty)
    r = subprocess.run([sys.executable, "-m", "dexlaunch", "eval", str(junk), "--scenario",
                        str(REPO / "scenarios" / "plumbrook.yaml")], capture_output=True, text=True,
                       timeout=60, cwd=REPO)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "junk.mcap" in r.stderr


def _track_route_everywhere(route, en: np.ndarray, s0: float) -> tuple[np.ndarray, np.ndarray]:
    """The reference: every segment measured for every point, those outside the window masked."""
    from hal.sim.evaluate import SEARCH_AHEAD, SEARCH_BACK

    a, ab = route.curve.points[:-1], np.diff(route.curve.points, axis=0)
    seg = np.maximum(np.linalg.norm(ab, axis=1), 1e-12)
    s_a = route.curve.s[:-1]
    out_s, out_l, hint = [], [], s0
    for q in en:
        ok = (s_a >= hint - SEARCH_BACK) & (s_a <= hint + SEARCH_AHEAD)
        ok = ok if ok.any() else np.ones_like(ok)
        t = np.clip(np.einsum("ij,ij->i", q - a, ab) / seg**2, 0.0, 1.0)
        foot = a + t[:, None] * ab
        i = int(np.argmin(np.where(ok, ((foot - q) ** 2).sum(axis=1), np.inf)))
        u, rel = ab[i] / seg[i], q - foot[i]
        hint = s_a[i] + t[i] * seg[i]
        out_s.append(hint)
        out_l.append(u[1] * rel[0] - u[0] * rel[1])
    return np.array(out_s), np.array(out_l)


def test_track_route_measures_only_the_window_with_the_same_result(shared_data: Path) -> None:
    """The windowed search (a few segments a point) against the reference (every segment), on
    the real SwRI route that loops twice, with points off the road and a jump the window misses."""
    from hal.sim.evaluate import track_route
    from hal.sim.runner import run_lockstep
    from hal.sim.scenario import load_scenario
    from hal.sim.world import World

    world = World(load_scenario(REPO / "scenarios" / "plumbrook.yaml"))  # its RNDF is in shared_data
    poses = run_lockstep(world, duration=40.0).poses
    en = world.frame.to_en(np.array([p.latitude for p in poses]), np.array([p.longitude for p in poses]))
    en = np.asarray(en).reshape(-1, 2)
    en[::37] += 4.0  # some points well off the lane
    en[len(en) // 2] += 500.0  # one far from anything: the window holds no nearer segment
    got = track_route(world.route, en, world.scenario.start.s)
    want = _track_route_everywhere(world.route, en, world.scenario.start.s)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])
