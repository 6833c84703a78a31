"""RNDF/MDF parsing and the road graph (thesis 5.1, 9.1): `load_rndf`, `load_mdf`, `RoadGraph`."""

from modules.roadnet.errors import Issue, MdfError, RndfError, RouteFileError
from modules.roadnet.graph import DEFAULT_LANE_WIDTH_M, LaneGeometry, RoadGraph, Successor
from modules.roadnet.ltp import LocalTangentPlane
from modules.roadnet.mdf_parser import check_mdf_against, load_mdf, parse_mdf
from modules.roadnet.model import FEET, MPH, LaneId, Mdf, Rndf, Wid
from modules.roadnet.rndf_parser import load_rndf, parse_rndf

__all__ = [
    "DEFAULT_LANE_WIDTH_M", "FEET", "MPH", "Issue", "LaneGeometry", "LaneId", "LocalTangentPlane",
    "Mdf", "MdfError", "Rndf", "RndfError", "RoadGraph", "RouteFileError", "Successor", "Wid",
    "check_mdf_against", "load_mdf", "load_rndf", "parse_mdf", "parse_rndf",
]
