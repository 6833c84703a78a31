"""The SideCamera node: one camera's frames in, its LineReport out (see detect_common.node)."""

from __future__ import annotations

from pydantic import Field

from modules.detect_common.node import CameraDetectorNode, CameraNodeParams
from modules.side_camera.core import SideCamera, SideCameraParams


class Params(CameraNodeParams):
    detector: SideCameraParams = Field(default_factory=SideCameraParams)


class SideCameraNode(CameraDetectorNode):
    Params = Params

    def make_core(self) -> SideCamera:
        return SideCamera(self.params.detector)
