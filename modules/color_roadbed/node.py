"""The ColorRoadbed node: one camera's frames in, its LineReport out (see detect_common.node)."""

from __future__ import annotations

from pydantic import Field

from modules.color_roadbed.core import ColorRoadbed, ColorRoadbedParams
from modules.detect_common.node import CameraDetectorNode, CameraNodeParams


class Params(CameraNodeParams):
    detector: ColorRoadbedParams = Field(default_factory=ColorRoadbedParams)


class ColorRoadbedNode(CameraDetectorNode):
    Params = Params

    @classmethod
    def make_core(cls, params: Params) -> ColorRoadbed:
        return ColorRoadbed(params.detector)
