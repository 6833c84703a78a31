"""The RakeEdge node: one camera's frames in, its LineReport out (see detect_common.node)."""

from __future__ import annotations

from pydantic import Field

from modules.detect_common.node import CameraDetectorNode, CameraNodeParams
from modules.rake_edge.core import RakeEdge, RakeEdgeParams


class Params(CameraNodeParams):
    detector: RakeEdgeParams = Field(default_factory=RakeEdgeParams)


class RakeEdgeNode(CameraDetectorNode):
    Params = Params

    @classmethod
    def make_core(cls, params: Params) -> RakeEdge:
        return RakeEdge(params.detector)
