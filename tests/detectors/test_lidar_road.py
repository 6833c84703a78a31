"""LIDAR Road Detector (thesis 6.5): curbs vs paint, the grazing-angle filter, accumulation."""

from __future__ import annotations

import numpy as np

from modules.detect_common.drive import scene_lidar
from modules.detect_common.result import Detection
from modules.detect_common.synthetic import LidarRoad as World
from modules.detect_common.synthetic import lidar_scan, road_lidar
from modules.lidar_road import LidarRoad, LidarRoadParams
from modules.lidar_road.core import motion_between
from topics.messages.lines import LineKind, LinePosition

CAL = road_lidar()


def drive(core: LidarRoad, world: World, scans: int, speed: float = 10.0, yaw_rate: float = 0.0) -> Detection:
    rng = np.random.default_rng(3)
    for _ in range(scans):
        core.add(lidar_scan(world, CAL, rng), CAL, motion_between(speed, yaw_rate, 1 / 75))
    return core.fit()


def test_a_barrier_on_a_raised_shoulder_is_no_curb() -> None:
    from modules.lidar_road.profile import curb_steps

    x = np.linspace(-1, 3, 81)
    z = np.where(x > 1.0, 0.15, 0.0) + np.where(x > 2.0, 0.25, 0.0)  # curb, then a step up off the road
    xyz = np.column_stack([x, np.full_like(x, 8.0), z])
    idx = curb_steps(xyz, 4, 0.07, 0.4, 0.04, np.full_like(x, 1.0), 0.005)
    assert np.round(x[idx], 2).tolist() == [1.0]


def test_one_scan_tells_curbs_from_paint() -> None:
    f = LidarRoad().features(lidar_scan(scene_lidar("nqe_curbs"), CAL, np.random.default_rng(0)), CAL)
    assert sorted(np.round(f.curbs[:, 0], 1).tolist()) == [-5.4, 1.8]
    assert np.round(f.paint[:, 0], 1).tolist() == [-1.8]


def test_shallow_beams_do_not_make_paint() -> None:
    # This scanner's side beams meet the ground at 9-10 deg: glints there, filtered below 10.
    world = World(left=-5.4, right=1.8, curb_height=0.0, paint_x=(), grazing_glare=150.0, glare_below=10.0)
    scan = lidar_scan(world, CAL, np.random.default_rng(0))
    f = LidarRoad(LidarRoadParams(min_grazing=10.0)).features(scan, CAL)
    assert len(f.paint) == 0 and len(f.false_paint) > 0
    unfiltered = LidarRoad(LidarRoadParams(min_grazing=0.0)).features(scan, CAL)
    assert len(unfiltered.paint) > 0  # without the filter the glare reads as paint


def test_accumulated_lines_with_kinds_and_positions() -> None:
    det = drive(LidarRoad(), scene_lidar("nqe_curbs"), 75)  # one second at 10 m/s
    by_pos = {f.position: f for f in det.fits}
    assert set(by_pos) == {LinePosition.LEFT_CURB, LinePosition.RIGHT_CURB, LinePosition.LEFT}
    assert by_pos[LinePosition.LEFT].kind is LineKind.PAINT
    assert by_pos[LinePosition.RIGHT_CURB].kind is LineKind.CURB
    for f, x in ((by_pos[LinePosition.LEFT_CURB], -5.4), (by_pos[LinePosition.RIGHT_CURB], 1.8)):
        y = np.linspace(f.start, f.valid_length, 5)
        assert np.abs(f.x_at(y) - x).max() < 0.05
        assert f.start < 0.0 and f.valid_length > 8.0  # collected over the 10 m driven


def test_a_turn_bends_the_accumulated_line() -> None:
    det = drive(LidarRoad(), scene_lidar("nqe_curbs"), 75, speed=5.0, yaw_rate=10.0)
    curb = next(f for f in det.fits if f.position is LinePosition.RIGHT_CURB)
    # Each scan sees the curb 1.8 m right while the vehicle turns right at 10 deg/s and 5 m/s:
    # the road it follows curves right with radius 5 / 0.1745 = 28.6 m, a = 1 / (2 R).
    assert abs(curb.a - 1 / (2 * 5 / np.radians(10.0))) < 0.005


def test_without_curbs_confidence_stays_low() -> None:
    det = drive(LidarRoad(), scene_lidar("no_curbs"), 75)
    assert det.fits and all(f.kind is LineKind.PAINT for f in det.fits)
    assert max(f.strength for f in det.fits) <= 0.5


def test_a_wrong_motion_never_carries_the_memory_into_a_fit() -> None:
    # One scan with a glitched stamp made the node dead-reckon over 1.8e9 s: reversing at
    # 1 m/s moved every remembered point 1.8e9 m ahead, and a fit claimed to hold that far.
    core = LidarRoad()
    world = scene_lidar("nqe_curbs")
    drive(core, world, 40)
    assert len(core.points)
    rng = np.random.default_rng(5)
    core.add(lidar_scan(world, CAL, rng), CAL, motion_between(-1.0, 0.0, 1.8e9))
    assert (core.points[:, 1] <= core.p.ahead).all()
    det = core.fit()
    assert all(f.valid_length <= core.p.ahead for f in det.fits), [f.valid_length for f in det.fits]
    # A motion that is not a number (a NaN speed in the state) forgets, instead of moving.
    drive(core, world, 10)
    core.add(lidar_scan(world, CAL, rng), CAL, motion_between(float("nan"), 0.0, 1 / 75))
    assert np.isfinite(core.points).all()
    assert len(core.points) <= len(core.features(lidar_scan(world, CAL, rng), CAL).curbs) + \
        len(core.features(lidar_scan(world, CAL, rng), CAL).paint) + 5  # one scan's worth
