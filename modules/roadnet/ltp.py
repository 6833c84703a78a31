"""Local tangent plane: WGS84 latitude/longitude <-> east/north metres about a reference point.

The map and the simulated vehicle share this frame (thesis Appendix C: the world frame is
lat/lon; metric work is done in a plane). Exact ECEF-based ENU, so it stays right over the
few kilometres of an Urban Challenge course; the inverse uses Bowring's latitude formula,
accurate to micrometres at these heights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

_A = 6378137.0  # WGS84 semi-major axis, m
_F = 1.0 / 298.257223563
_E2 = _F * (2.0 - _F)  # first eccentricity squared
_B = _A * (1.0 - _F)
_EP2 = _E2 / (1.0 - _E2)  # second eccentricity squared


def _ecef(lat: NDArray[np.float64], lon: NDArray[np.float64], h: NDArray[np.float64]) -> NDArray[np.float64]:
    la, lo = np.radians(lat), np.radians(lon)
    n = _A / np.sqrt(1.0 - _E2 * np.sin(la) ** 2)
    return np.stack([(n + h) * np.cos(la) * np.cos(lo), (n + h) * np.cos(la) * np.sin(lo),
                     (n * (1.0 - _E2) + h) * np.sin(la)], axis=-1)


@dataclass(frozen=True)
class LocalTangentPlane:
    """East-north-up plane tangent to the ellipsoid at (lat0, lon0, alt0)."""

    lat0: float
    lon0: float
    alt0: float = 0.0

    def _rotation(self) -> NDArray[np.float64]:
        la, lo = np.radians(self.lat0), np.radians(self.lon0)
        return np.array([
            [-np.sin(lo), np.cos(lo), 0.0],
            [-np.sin(la) * np.cos(lo), -np.sin(la) * np.sin(lo), np.cos(la)],
            [np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)],
        ])

    def to_local(self, lat: ArrayLike, lon: ArrayLike, alt: ArrayLike = 0.0) -> NDArray[np.float64]:
        """(..., 3) east, north, up in metres; drop the last column for the plane."""
        lat_a, lon_a = np.asarray(lat, float), np.asarray(lon, float)
        h = np.broadcast_to(np.asarray(alt, float), lat_a.shape)
        d = _ecef(lat_a, lon_a, h) - _ecef(np.array(self.lat0), np.array(self.lon0), np.array(self.alt0))
        return d @ self._rotation().T

    def to_en(self, lat: ArrayLike, lon: ArrayLike) -> NDArray[np.float64]:
        """(..., 2) east, north in metres, at the reference height."""
        return self.to_local(lat, lon)[..., :2]

    def to_geodetic(self, east: ArrayLike, north: ArrayLike, up: ArrayLike = 0.0
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(lat, lon, alt) of local points; `up` is height above the plane, not the ellipsoid."""
        e, n = np.asarray(east, float), np.asarray(north, float)
        u = np.broadcast_to(np.asarray(up, float), e.shape)
        enu = np.stack([e, n, u], axis=-1)
        xyz = enu @ self._rotation() + _ecef(np.array(self.lat0), np.array(self.lon0), np.array(self.alt0))
        x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
        p = np.hypot(x, y)
        theta = np.arctan2(z * _A, p * _B)
        lat = np.arctan2(z + _EP2 * _B * np.sin(theta) ** 3, p - _E2 * _A * np.cos(theta) ** 3)
        lon = np.arctan2(y, x)
        nrad = _A / np.sqrt(1.0 - _E2 * np.sin(lat) ** 2)
        alt = p / np.cos(lat) - nrad
        return np.degrees(lat), np.degrees(lon), alt

    def to_latlon(self, east: ArrayLike, north: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lat, lon) of points on the plane, projected back to the reference height.

        The plane point is dropped along the local vertical to the reference height so that
        to_latlon(to_en(p)) == p for points on the ellipsoid near the reference.
        """
        e, n = np.asarray(east, float), np.asarray(north, float)
        # The plane falls below the ellipsoid by ~d^2/2R; lift the point by that much so the
        # round trip is exact to millimetres over kilometres (one fixed-point step is enough).
        lat, lon, alt = self.to_geodetic(e, n)
        up = self.to_local(lat, lon, self.alt0)[..., 2]
        lat, lon, _ = self.to_geodetic(e, n, -up)
        return lat, lon
