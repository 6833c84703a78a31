"""Mounting rotations of sensors on the vehicle (thesis Appendix B, frames of Appendix C).

Vehicle axes: x right, y forward, z up (right-handed). Angles follow PhysicalState's signs:
yaw clockwise from +y seen from above, pitch nose (boresight) up positive, roll right side
down positive. A sensor body starts aligned with the vehicle and is turned by roll about its
forward axis, then pitch about its right axis, then yaw about the vertical.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _rx(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, slots=True)
class Mount:
    """Where a sensor sits on the vehicle: position (m) and angles (deg), Appendix B."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0
    yaw: float = 0.0

    @property
    def position(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z], dtype=float)

    def body_to_vehicle(self) -> np.ndarray:
        """3x3 rotation taking body (right, forward, up) vectors into vehicle axes."""
        # +z rotation turns +y towards -x, so a clockwise yaw is a negative z rotation; +x
        # rotation lifts +y towards +z (nose up); +y rotation takes +x towards -z (right down).
        return _rz(-np.radians(self.yaw)) @ _rx(np.radians(self.pitch)) @ _ry(np.radians(self.roll))

    def to_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in ("x", "y", "z", "pitch", "roll", "yaw")}


# Camera optical axes (OpenCV: x right, y down, z along the boresight) in body axes.
OPTICAL_IN_BODY = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
