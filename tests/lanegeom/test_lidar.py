"""LIDAR calibration: R-theta scans to local x, y, z (Appendix B, thesis 4.3)."""

import numpy as np
import pytest

from modules.lanegeom.lidar import LidarCalibration, pitch_to_meet_ground
from modules.lanegeom.rotation import Mount

ANGLES = 45.0 + 0.5 * np.arange(181)  # LMS291: 181 beams at 0.5 deg, 90 deg straight ahead


def _ground_ranges(cal: LidarCalibration) -> np.ndarray:
    """Range of each beam to flat ground z = 0, by intersecting the beam rays."""
    unit = cal.scan_to_local(np.ones(181)) - cal.mount.position
    return cal.mount.z / -unit[:, 2]


def test_dexter_lidar_meets_the_ground_about_7m_ahead():
    cal = LidarCalibration("road", Mount(y=2.0, z=1.0, pitch=pitch_to_meet_ground(1.0, 7.0)))
    pts = cal.scan_to_local(_ground_ranges(cal))
    assert np.allclose(pts[:, 2], 0.0, atol=1e-9)  # every beam lands on the ground
    assert pts[90, 0] == pytest.approx(0.0, abs=1e-9) and pts[90, 1] == pytest.approx(2.0 + 7.0)
    assert pts[0, 0] > 0 > pts[180, 0]  # beam 0 (45 deg) to the right, beam 180 to the left
    assert np.all(np.diff(pts[:, 0]) < 0)


def test_yaw_roll_and_translation():
    scan = np.full(181, 10.0)
    level = LidarCalibration("l", Mount(x=0.5, y=1.0, z=0.8))
    pts = level.scan_to_local(scan)
    assert np.allclose(pts[90], [0.5, 11.0, 0.8]) and np.allclose(pts[:, 2], 0.8)
    yawed = LidarCalibration("l", Mount(yaw=10.0)).scan_to_local(scan)
    assert np.degrees(np.arctan2(yawed[90, 0], yawed[90, 1])) == pytest.approx(10.0)  # clockwise = right
    rolled = LidarCalibration("l", Mount(roll=5.0)).scan_to_local(scan)
    assert rolled[0, 2] < 0 < rolled[180, 2]  # right side down
    assert np.isnan(level.scan_to_local(np.array([np.nan, 5.0]))[0]).all()
    t = level.transform()
    assert np.allclose((t @ np.array([0.0, 10.0, 0.0, 1.0]))[:3], pts[90])


def test_scan_message_uses_its_own_angles():
    from topics.messages.sensors import LidarScan

    ranges = np.full(181, 8.0, np.float32)
    ranges[3] = np.nan
    msg = LidarScan(stamp=1, ranges=ranges, flags=np.where(np.isnan(ranges), 0x1FFF, 0).astype(np.uint16),
                    reflectivity=np.zeros(181, np.uint8), start_angle=40.0, resolution=0.5)
    cal = LidarCalibration("road", Mount(z=1.0))
    pts = cal.scan_message_to_local(msg)
    assert np.isnan(pts[3]).all() and np.allclose(pts[100], [0.0, 8.0, 1.0], atol=1e-6)  # 40 + 100*0.5 = 90
