"""LIDAR Road Detector (thesis 6.5): curbs and painted lines from range and reflectivity scans."""

from modules.lidar_road.core import LidarRoad, LidarRoadParams

__all__ = ["LidarRoad", "LidarRoadParams"]
