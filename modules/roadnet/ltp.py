"""Local tangent plane of a map: WGS84 latitude/longitude <-> east/north metres about a fixed
reference point (thesis Appendix C: the world frame is lat/lon; metric work is done in a plane).

This is `modules.lanegeom.frames.LocalFrame` with heading 0 (local x = east, y = north), so the
map, the lane observer's local frames and the simulated vehicle all share one projection: a
point is slid along its ellipsoid normal onto the plane, and world -> plane -> world is exact
to well under a millimetre over an Urban Challenge course.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from modules.lanegeom.frames import LocalFrame

_EARTH_RADIUS_M = 6_371_008.8  # mean radius (IUGG); plenty for a "too far" check


@dataclass(frozen=True)
class LocalTangentPlane:
    """East-north plane tangent to the WGS84 ellipsoid at (lat0, lon0, alt0)."""

    lat0: float
    lon0: float
    alt0: float = 0.0
    _frame: LocalFrame = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_frame", LocalFrame(self.lat0, self.lon0, 0.0, self.alt0))

    def to_en(self, lat: ArrayLike, lon: ArrayLike) -> NDArray[np.float64]:
        """(..., 2) east, north in metres of points given by latitude/longitude (deg)."""
        lat_a, lon_a = np.broadcast_arrays(np.asarray(lat, float), np.asarray(lon, float))
        en = self._frame.to_local(lat_a.ravel(), lon_a.ravel())
        return en.reshape(*lat_a.shape, 2)

    def to_latlon(self, east: ArrayLike, north: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lat, lon) in degrees of plane points, shaped like `east`."""
        e, n = np.broadcast_arrays(np.asarray(east, float), np.asarray(north, float))
        lat, lon = self._frame.to_world(np.stack([e.ravel(), n.ravel()], axis=1))
        return lat.reshape(e.shape), lon.reshape(e.shape)

    def distance_m(self, lat: ArrayLike, lon: ArrayLike) -> NDArray[np.float64]:
        """Great-circle distance (m, mean-radius sphere) of points from the reference point.

        The plane only holds points near the reference: the slide along the normal grows
        without bound towards 90 degrees away, and beyond that it folds back (the antipode
        lands on the reference), so callers check this before trusting `to_en`.
        """
        la, lo = np.radians(np.asarray(lat, float)), np.radians(np.asarray(lon, float))
        la0, lo0 = np.radians(self.lat0), np.radians(self.lon0)
        h = np.sin((la - la0) / 2) ** 2 + np.cos(la) * np.cos(la0) * np.sin((lo - lo0) / 2) ** 2
        return 2 * _EARTH_RADIUS_M * np.arcsin(np.sqrt(np.clip(h, 0.0, 1.0)))
