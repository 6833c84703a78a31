"""LIDAR calibration (thesis Appendix B): R-theta scans to local x, y, z.

The scanner's beams lie in its own x-y plane (x right, y forward): beam i points at
`start_angle + i * resolution` degrees, 0 = right, 90 = straight ahead (LMS291, thesis 4.3).
The mount (translation, pitch, roll, yaw relative to the GPS centre) turns them into the vehicle
frame. DEXTER's road LIDAR was pitched down to meet the ground about 7 m ahead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from modules.lanegeom.rotation import Mount
from topics.messages.sensors import LidarScan


@dataclass(slots=True)
class LidarCalibration:
    """A LIDAR's mounting transform, saved in the same YAML form as camera calibrations."""

    calibration_id: str
    mount: Mount
    residuals: dict[str, float] = field(default_factory=dict)
    notes: str = ""

    def transform(self) -> np.ndarray:
        """4x4 homogeneous transform from scanner to vehicle coordinates."""
        t = np.eye(4)
        t[:3, :3] = self.mount.body_to_vehicle()
        t[:3, 3] = self.mount.position
        return t

    def scan_to_local(self, ranges: np.ndarray, start_angle: float = 45.0, resolution: float = 0.5) -> np.ndarray:
        """`(n, 3)` local x, y, z of each beam; NaN rows where the range is NaN."""
        r = np.asarray(ranges, dtype=float)
        theta = np.radians(start_angle + resolution * np.arange(r.size))
        scanner = np.column_stack([r * np.cos(theta), r * np.sin(theta), np.zeros_like(r)])
        return scanner @ self.mount.body_to_vehicle().T + self.mount.position

    def scan_message_to_local(self, scan: LidarScan) -> np.ndarray:
        """`(181, 3)` local points of a bus scan; invalid beams (NaN ranges) stay NaN."""
        return self.scan_to_local(scan.ranges, scan.start_angle, scan.resolution)


def pitch_to_meet_ground(height: float, distance: float) -> float:
    """Pitch (deg, negative = down) that puts the straight-ahead beam on flat ground `distance` ahead."""
    return -float(np.degrees(np.arctan2(height, distance)))
