"""The true lane around the car in its true local frame (Appendix C: x right, y forward), as
the line fits of thesis section 6 (`x = a*y**2 + b*y + c`): the lane's centre line and its left
and right boundaries, fitted over the route from 2 m behind to `ahead` m ahead. Ground truth
for scoring detectors, published by the world node on dex/truth/lanes.
"""

from __future__ import annotations

import numpy as np

from hal.sim.render import vehicle_to_world
from hal.sim.world import World, right_normals
from modules.lanegeom.fit import polyfit_xy
from topics.messages import LineFit, TrueLanes
from topics.messages.lines import LinePosition


class TrueLaneTracker:
    """Follows the car along the route (in order, for looping routes) and fits the true lane."""

    def __init__(self, world: World, ahead: float = 40.0) -> None:
        self.world, self.ahead = world, ahead
        self.s = world.scenario.start.s

    def lanes(self, stamp: int, east: float, north: float, heading: float) -> TrueLanes:
        from hal.sim.evaluate import track_route

        route = self.world.route
        s, _ = track_route(route, np.array([[east, north]]), self.s)
        self.s = float(s[0])
        ss = np.arange(max(0.0, self.s - 2.0), min(route.curve.length, self.s + self.ahead), 0.5)
        width = route.width_at(self.s)
        if len(ss) < 4:
            return TrueLanes(stamp=stamp, source="sim_world", lane_width=width)
        centre = route.curve.at(ss)
        normals = right_normals(centre)
        half = np.interp(ss, route.curve.s, route.widths)[:, None] / 2
        inv = np.linalg.inv(vehicle_to_world(east, north, heading))

        def fit(points: np.ndarray, position: LinePosition) -> LineFit:
            local = np.column_stack([points, np.ones(len(points))]) @ inv.T
            a, b, c = polyfit_xy(local[:, 0], local[:, 1], 2)
            return LineFit(a=float(a), b=float(b), c=float(c), confidence=1.0,
                           valid_length=float(max(0.0, local[:, 1].max())), start=float(local[:, 1].min()),
                           position=position, source="truth")

        piece = self.world.pieces[0]
        return TrueLanes(
            stamp=stamp, source="sim_world", lane_width=width, segment_id=piece.lane.a, lane_id=piece.lane.b,
            centerline=fit(centre, LinePosition.UNKNOWN),
            lines=[fit(centre - normals * half, LinePosition.LEFT), fit(centre + normals * half, LinePosition.RIGHT)],
        )
