"""Texture Road Detector (thesis 6.3): texture classification, rows grown from the bottom."""

from modules.texture_road.core import TextureRoad, TextureRoadParams

__all__ = ["TextureRoad", "TextureRoadParams"]
