"""Rake Edge Detector (thesis 6.1): scanline rakes, 1-D edges, paint shape test, RANSAC."""

from modules.rake_edge.core import RakeEdge, RakeEdgeParams

__all__ = ["RakeEdge", "RakeEdgeParams"]
