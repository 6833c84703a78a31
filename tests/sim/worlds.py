"""Small worlds for the simulator tests: a straight two-lane road as a real RNDF file."""

from __future__ import annotations

import math
from pathlib import Path

from hal.sim.scenario import Scenario, scenario_from_dict
from hal.sim.world import World

LAT0, LON0 = 41.0, -81.6
M_PER_DEG_LAT = 111_000.0


def straight_rndf(path: Path, length_m: float = 120.0, lane_offset_m: float = 1.8, points: int = 6) -> Path:
    """Segment 1: lane 1.1 northbound at east=+offset, lane 1.2 southbound at east=-offset."""
    m_per_deg_lon = M_PER_DEG_LAT * math.cos(math.radians(LAT0))
    d_lon = lane_offset_m / m_per_deg_lon

    def wp(lane: int, k: int, north: float, lon: float) -> str:
        return f"1.{lane}.{k}\t{LAT0 + north / M_PER_DEG_LAT:.8f}\t{lon:.8f}"

    norths = [length_m * i / (points - 1) for i in range(points)]
    lines = ["RNDF_name\tstraight", "num_segments\t1", "num_zones\t0", "format_version\t1.0",
             "segment\t1", "num_lanes\t2", "segment_name\tstraight",
             "lane\t1.1", f"num_waypoints\t{points}", "lane_width\t12", "left_boundary\tdouble_yellow"]
    lines += [wp(1, k + 1, n, LON0 + d_lon) for k, n in enumerate(norths)]
    lines += ["end_lane", "lane\t1.2", f"num_waypoints\t{points}", "lane_width\t12",
              "left_boundary\tdouble_yellow"]
    lines += [wp(2, k + 1, n, LON0 - d_lon) for k, n in enumerate(reversed(norths))]
    lines += ["end_lane", "end_segment", "end_file", ""]
    path.write_text("\n".join(lines))
    return path


def straight_world(tmp: Path, preset: str, **extra: object) -> World:
    rndf = straight_rndf(tmp / "straight.rndf")
    data: dict[str, object] = {"name": f"straight_{preset}", "rndf": str(rndf), "preset": preset,
                               "route": {"lanes": ["1.1"]}, "lane_width": 3.6,
                               "ground": {"resolution": 0.04, "margin": 10.0}}
    data.update(extra)
    sc: Scenario = scenario_from_dict(data, tmp)
    return World(sc)
