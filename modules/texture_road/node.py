"""The TextureRoad node: one camera's frames in, its LineReport out (see detect_common.node)."""

from __future__ import annotations

from pydantic import Field

from modules.detect_common.node import CameraDetectorNode, CameraNodeParams
from modules.texture_road.core import TextureRoad, TextureRoadParams


class Params(CameraNodeParams):
    detector: TextureRoadParams = Field(default_factory=TextureRoadParams)


class TextureRoadNode(CameraDetectorNode):
    Params = Params

    @classmethod
    def make_core(cls, params: Params) -> TextureRoad:
        return TextureRoad(params.detector)
