"""Color Roadbed Detector (thesis 6.2): road-width windows slid across a colour plane."""

from modules.color_roadbed.core import ColorRoadbed, ColorRoadbedParams

__all__ = ["ColorRoadbed", "ColorRoadbedParams"]
