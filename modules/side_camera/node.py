"""The SideCamera node: one camera's frames in, its LineReport out (see detect_common.node)."""

from __future__ import annotations

from pydantic import Field

from modules.detect_common.node import CameraDetectorNode, CameraNodeParams
from modules.side_camera.core import SideCamera, SideCameraParams


class Params(CameraNodeParams):
    camera: str = Field("side_left", description="camera id: reads dex/camera/<camera>/frame")
    detector: SideCameraParams = Field(default_factory=SideCameraParams)


class SideCameraNode(CameraDetectorNode):
    Params = Params

    @classmethod
    def make_core(cls, params: Params) -> SideCamera:
        p = params.detector
        if "side" not in p.model_fields_set and "right" in params.camera:
            p = p.model_copy(update={"side": "right"})  # the side follows the camera unless set
        return SideCamera(p)
