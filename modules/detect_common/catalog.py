"""The detectors by name: core class, params class and what they read (for the CLI and bench)."""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Entry:
    module: str
    core: str
    params: str
    sensor: str  # "camera" or "lidar"
    cameras: tuple[str, ...]  # the rig's cameras it runs on (bench, docs)
    section: str

    def load(self) -> tuple[type[Any], type[Any]]:
        mod = importlib.import_module(self.module)
        return getattr(mod, self.core), getattr(mod, self.params)


FRONT = ("front_left", "front_center", "front_right")
SIDES = ("side_left", "side_right")

DETECTORS: dict[str, Entry] = {
    "edge_crawler": Entry("modules.edge_crawler.core", "EdgeCrawler", "EdgeCrawlerParams", "camera", FRONT, "7"),
    "rake_edge": Entry("modules.rake_edge.core", "RakeEdge", "RakeEdgeParams", "camera", ("front_center",), "6.1"),
    "color_roadbed": Entry("modules.color_roadbed.core", "ColorRoadbed", "ColorRoadbedParams", "camera",
                           ("front_left",), "6.2"),
    "texture_road": Entry("modules.texture_road.core", "TextureRoad", "TextureRoadParams", "camera",
                          ("front_left",), "6.3"),
    "side_camera": Entry("modules.side_camera.core", "SideCamera", "SideCameraParams", "camera", SIDES, "6.4"),
    "lidar_road": Entry("modules.lidar_road.core", "LidarRoad", "LidarRoadParams", "lidar", (), "6.5"),
}
