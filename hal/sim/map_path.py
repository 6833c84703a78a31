"""The map-only path source (thesis 9.1 with no sensors, 5.2: each tier runs without the one
below): the a priori map along the route, from where the car believes it is, sent as
breadcrumbs about 1 m apart. The Lane Observer later replaces it.

`MapPath` is the pure core; `MapPathSource` binds it to dex/vehicle/state ->
dex/vehicle/breadcrumbs (the UDP bridge forwards those to the vehicle controller).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, Field

from hal.sim.evaluate import SEARCH_AHEAD, SEARCH_BACK
from hal.sim.world import RoutePath
from topics.messages import Breadcrumbs, PhysicalState
from topics.runtime import Module


class MapPath:
    """Breadcrumbs along a route polyline from the point nearest the believed position."""

    def __init__(self, route: RoutePath, speed: float, ahead: float = 40.0, behind: float = 3.0,
                 s0: float = 0.0) -> None:
        self.route, self.speed, self.ahead, self.behind = route, speed, ahead, behind
        self.s: float = s0  # progress; the search stays near it, so a looping route is kept in order

    def locate(self, en: NDArray[np.float64]) -> float:
        c = self.route.curve
        a, b = c.points[:-1], c.points[1:]
        ab = b - a
        seg = np.maximum(np.linalg.norm(ab, axis=1), 1e-12)
        ok = (c.s[:-1] >= self.s - SEARCH_BACK) & (c.s[:-1] <= self.s + SEARCH_AHEAD)
        t = np.clip(np.einsum("ij,ij->i", en - a, ab) / seg**2, 0.0, 1.0)
        foot = a + t[:, None] * ab
        d2 = np.where(ok, np.einsum("ij,ij->i", foot - en, foot - en), np.inf)
        i = int(np.argmin(d2))
        self.s = float(c.s[i] + t[i] * seg[i])
        return self.s

    def crumbs(self, believed_en: NDArray[np.float64], spacing: float = 1.0) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """(points (n, 2), speed limit per point, lane width) ahead of the believed position."""
        s = self.locate(np.asarray(believed_en, float))
        end = min(self.route.curve.length, s + self.ahead)
        ss = np.arange(max(0.0, s - self.behind), end, spacing)
        if len(ss) < 2:
            ss = np.array([max(0.0, end - 1.0), end])
        speed = np.full(len(ss), self.speed)
        return self.route.curve.at(ss), speed, self.route.width_at(s)


class MapPathParams(BaseModel):
    model_config = {"extra": "forbid"}

    scenario: str = Field(description="scenario YAML (its map error gives the a priori map)")
    rate_hz: float = Field(10.0, gt=0.0, le=100.0)


class MapPathSource(Module):
    """dex/vehicle/state (believed pose) -> dex/vehicle/breadcrumbs along the a priori map."""

    Params = MapPathParams

    async def setup(self) -> None:
        from hal.sim.scenario import load_scenario
        from hal.sim.world import World

        world = World(load_scenario(self.params.scenario))
        self.frame = world.frame
        self.core = MapPath(world.map_route, world.scenario.speed, s0=world.scenario.start.s)
        self.vehicle_state = self.input("dex/vehicle/state")
        self.out = self.output("dex/vehicle/breadcrumbs")
        self.seq = 0
        self.every(1.0 / self.params.rate_hz, self.step)

    async def step(self) -> None:
        st: PhysicalState | None = self.vehicle_state.get()
        if st is None:
            return
        en = self.frame.to_en(st.latitude, st.longitude).reshape(2)
        pts, speed, width = self.core.crumbs(en)
        lat, lon = self.frame.to_latlon(pts[:, 0], pts[:, 1])
        self.seq += 1
        self.out.put(Breadcrumbs(stamp=self.clock.now_ns(), source=self.name, sequence=self.seq,
                                 latitude=lat, longitude=lon, speed_limit=speed, lane_width=width))
