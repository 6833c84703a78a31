"""World <-> local frames, thesis Appendix C, through a WGS84 local tangent plane.

World: latitude/longitude (deg), heading clockwise from north. Local: x right, y forward (m),
origin at the vehicle, heading clockwise from +y. The local plane is the tangent plane (ENU) at
the vehicle's geodetic position, turned by its heading. A world point without altitude is taken
where the ellipsoid normal through it meets that plane, so world -> local -> world is exact to
rounding (well under 1 mm at 2 km), and a point 2 km away is not 0.3 m "below" the plane.
"""

from __future__ import annotations

import numpy as np

from modules.lanegeom.pose import PoseChange
from topics.messages.vehicle import PhysicalState

WGS84_A = 6378137.0  # m, semi-major axis
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)  # first eccentricity squared


def geodetic_to_ecef(lat_deg: np.ndarray, lon_deg: np.ndarray, alt: np.ndarray | float = 0.0) -> np.ndarray:
    """`(..., 3)` ECEF metres of geodetic points."""
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    sl, cl = np.sin(lat), np.cos(lat)
    n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * sl * sl)  # prime vertical radius of curvature
    alt = np.asarray(alt, dtype=float)
    return np.stack([(n + alt) * cl * np.cos(lon), (n + alt) * cl * np.sin(lon), (n * (1.0 - WGS84_E2) + alt) * sl], axis=-1)


def ecef_to_geodetic(xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Latitude, longitude (deg) and altitude (m) of `(..., 3)` ECEF points (Bowring iteration)."""
    xyz = np.asarray(xyz, dtype=float)
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    lon = np.arctan2(y, x)
    p = np.hypot(x, y)
    lat = np.arctan2(z, p * (1.0 - WGS84_E2))
    for _ in range(6):  # converges to ~1e-15 rad within 3-4 steps near the surface
        sl = np.sin(lat)
        n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * sl * sl)
        lat = np.arctan2(z + WGS84_E2 * n * sl, p)
    sl, cl = np.sin(lat), np.cos(lat)
    n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * sl * sl)
    # The better-conditioned altitude formula for each latitude band.
    alt = np.where(np.abs(cl) > 0.5, p / np.where(cl == 0, 1, cl) - n, z / np.where(sl == 0, 1, sl) - n * (1 - WGS84_E2))
    return np.degrees(lat), np.degrees(lon), alt


def enu_basis(lat_deg: float, lon_deg: float) -> np.ndarray:
    """3x3 rows: east, north, up unit vectors in ECEF at a geodetic point."""
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    return np.array([[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]])


class LocalFrame:
    """The local frame of one physical state: converts world <-> local (Appendix C)."""

    def __init__(self, latitude: float, longitude: float, heading_deg: float, altitude: float = 0.0) -> None:
        self.origin = geodetic_to_ecef(latitude, longitude, altitude)
        self.enu = enu_basis(latitude, longitude)
        self.altitude = altitude
        h = np.radians(heading_deg)
        ch, sh = np.cos(h), np.sin(h)
        # Rows: local x (right) and y (forward) as ENU vectors; forward = (sin h, cos h).
        self.local_in_enu = np.array([[ch, -sh], [sh, ch]])

    @classmethod
    def from_state(cls, state: PhysicalState) -> LocalFrame:
        return cls(state.latitude, state.longitude, state.heading, state.altitude)

    def to_local(self, lat_deg: np.ndarray, lon_deg: np.ndarray) -> np.ndarray:
        """`(n, 2)` local x, y of world points, on the tangent plane along their ellipsoid normals."""
        lat, lon = np.atleast_1d(np.asarray(lat_deg, dtype=float)), np.atleast_1d(np.asarray(lon_deg, dtype=float))
        base = geodetic_to_ecef(lat, lon, self.altitude)
        normal = geodetic_to_ecef(lat, lon, self.altitude + 1.0) - base  # exact: ECEF is linear in altitude
        up = self.enu[2]
        # Slide each point along its normal until it lies on the plane (up component 0).
        s = -((base - self.origin) @ up) / (normal @ up)
        enu = (base + s[:, None] * normal - self.origin) @ self.enu[:2].T
        return enu @ self.local_in_enu.T

    def to_world(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Latitude and longitude (deg) of `(n, 2)` local points on the tangent plane."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        en = xy @ self.local_in_enu  # transpose of a rotation is its inverse
        ecef = self.origin + en @ self.enu[:2]
        lat, lon, _ = ecef_to_geodetic(ecef)
        return lat, lon

    def heading_to_local(self, heading_deg: np.ndarray) -> np.ndarray:
        """World heading (deg from north) -> local heading (deg from +y), both clockwise."""
        return _wrap_deg(np.asarray(heading_deg, dtype=float) - self._heading_deg())

    def heading_to_world(self, heading_deg: np.ndarray) -> np.ndarray:
        return _wrap_deg(np.asarray(heading_deg, dtype=float) + self._heading_deg())

    def _heading_deg(self) -> float:
        return float(np.degrees(np.arctan2(self.local_in_enu[1, 0], self.local_in_enu[0, 0])))


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    return (a + 180.0) % 360.0 - 180.0


def world_to_local(state: PhysicalState, lat_deg: np.ndarray, lon_deg: np.ndarray) -> np.ndarray:
    """`(n, 2)` local x, y of world points seen from `state` (Appendix C)."""
    return LocalFrame.from_state(state).to_local(lat_deg, lon_deg)


def local_to_world(state: PhysicalState, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Latitude and longitude (deg) of local points seen from `state` (Appendix C)."""
    return LocalFrame.from_state(state).to_world(xy)


def pose_change(old: PhysicalState, new: PhysicalState) -> PoseChange:
    """Where the vehicle is at `new`, in its local frame at `old` (for 8.2.2 and 9.2 step 1)."""
    xy = LocalFrame.from_state(old).to_local([new.latitude], [new.longitude])[0]
    dh = _wrap_deg(np.asarray(new.heading - old.heading))
    return PoseChange(dx=float(xy[0]), dy=float(xy[1]), dheading=float(np.radians(dh)))
