"""The thin node every camera detector shares (thesis 5.2, 6): frames in, LineReport out.

Subscribes `dex/camera/<camera>/frame` keeping only the newest frame, so it runs at the
camera's rate or as fast as it can, reads the road context (latest, may be absent) and
publishes the core's lines on `dex/detect/<name>/lines`. The core runs in a worker thread so the
module's heartbeat keeps beating while an image is processed.
"""

from __future__ import annotations

import asyncio
import logging
from typing import Any, ClassVar

from pydantic import BaseModel, Field

from modules.detect_common.frame import frame_to_bgr
from modules.detect_common.ground import frame_size_problem
from modules.lanegeom import CameraCalibration
from modules.lanegeom.calibration_io import calibration_problems, load_calibration_as
from topics.messages import CameraFrame
from topics.runtime import FiniteParams, Module

log = logging.getLogger("modules.detect_common.node")


class CameraNodeParams(FiniteParams):
    model_config = {"extra": "forbid"}
    camera: str = Field("front_center", description="camera id: reads dex/camera/<camera>/frame")
    calibration: str = Field(..., description="camera calibration YAML (lanegeom format)")


class CameraDetectorNode(Module):
    """Subclasses set `Params` (with a `detector` field) and `make_core`.

    `make_core` is a classmethod of the node's params alone, so that bench/detectors.py builds
    exactly the core a manifest entry runs."""

    Params: ClassVar[type[BaseModel]] = CameraNodeParams

    @classmethod
    def make_core(cls, params: Any) -> Any:
        raise NotImplementedError

    @classmethod
    def preflight(cls, params: Any) -> list[tuple[str, str]]:
        return [("calibration", why) for why in calibration_problems(params.calibration, CameraCalibration)]

    async def setup(self) -> None:
        self.cal = load_calibration_as(self.params.calibration, CameraCalibration)
        self.core = self.make_core(self.params)
        self.detector_name = self.params.detector.name
        self.out = self.output(f"dex/detect/{self.detector_name}/lines")
        self.ctx = self.input("dex/tracker/context", optional=True)  # works without it (issue 9)
        self.frames_done = 0
        self.frames_refused = 0
        self._sizes_logged: set[tuple[int, int]] = set()
        self.on(f"dex/camera/{self.params.camera}/frame", self.on_frame, maxlen=1)

    async def on_frame(self, frame: CameraFrame) -> None:
        problem = frame_size_problem(self.cal, frame.width, frame.height)
        if problem is not None:  # dropped and counted; logged once per frame size
            self.frames_refused += 1
            self.message = f"{self.frames_refused} frames refused: {problem}"
            if (frame.width, frame.height) not in self._sizes_logged:
                self._sizes_logged.add((frame.width, frame.height))
                log.warning("%s: %s", self.name, problem)
            return
        bgr = frame_to_bgr(frame)
        det = await asyncio.to_thread(self.core.detect, bgr, self.cal, self.ctx.get())
        self.out.put(det.report(frame.stamp, self.detector_name, frame.camera_id))
        self.frames_done += 1
