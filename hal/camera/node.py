"""`hal.camera.node:CameraNode`: one camera on the bus (thesis 4.2, DESIGN.md data flow).

Publishes `dex/camera/<camera_id>/frame` (topics.messages.CameraFrame) at the camera's rate,
raw YUV 4:2:2 or BGR as `encoding` says, with the camera's calibration id. The rate is held by
the device, or for recordings by an absolute schedule (hal.camera.pacing), never by
sleep(period). `fps`, when given, is asked of a device (v4l2, iidc) whose spec has no fps=, and
a faster source (a camera, or a recording at its own rate) is decimated to it on an absolute
grid. A recording plays at its spec's fps=, else its sidecar timing, else its container's rate. Dropped frames, late reads and reconnects are counted
and reported in the module status (`dropped` for the topic, the rest in `message`).

    python -m topics.runtime hal.camera.node:CameraNode --name camera_front_center \
        --params '{"spec": "v4l2:/dev/video0?width=640&height=480&fps=15&format=YUYV",
                   "camera_id": "front_center", "calibration_id": "front_center_6mm"}'
"""

from __future__ import annotations

import asyncio
import logging
from typing import Literal

import cv2
from pydantic import BaseModel, ConfigDict, Field, field_validator

from hal.camera.errors import CameraError
from hal.camera.pump import CameraPump
from hal.camera.spec import parse_spec
from topics.messages import ModuleState, ModuleStatus
from topics.registry import concrete
from topics.runtime import Module

log = logging.getLogger("hal.camera")


class Params(BaseModel):
    model_config = ConfigDict(extra="forbid")

    spec: str = Field(description="camera spec, e.g. v4l2:/dev/video0?fps=15 or file:drive.avi")
    camera_id: str = Field(pattern=r"^[A-Za-z0-9_]+$", description="topic chunk: dex/camera/<id>/frame")
    calibration_id: str = ""
    encoding: Literal["yuyv", "uyvy", "bgr8", "mono8"] = "yuyv"
    fps: float = Field(default=0.0, ge=0.0, description="publish rate; 0 = the camera's own")
    read_timeout_s: float = Field(default=1.0, gt=0.0)

    @field_validator("spec")
    @classmethod
    def _spec_parses(cls, value: str) -> str:
        parse_spec(value)  # SpecError is a ValueError: pydantic reports it with the field
        return value


class CameraNode(Module):
    Params = Params
    EXIT_ON_ERROR = True  # a fatal camera error ends the process; the launcher decides

    async def setup(self) -> None:
        p: Params = self.params
        # One camera per process: OpenCV's thread pool would only spin on a 640x480 cvtColor
        # (measured: 2.8 -> 2.2 ms CPU a frame with one thread).
        cv2.setNumThreads(1)
        self.topic = concrete("dex/camera/*/frame", p.camera_id)
        self.out = self.output(self.topic)
        self.pump = CameraPump(
            p.spec, p.camera_id, self.out.put, calibration_id=p.calibration_id,
            encoding=p.encoding, fps=p.fps, source=self.name, read_timeout_s=p.read_timeout_s,
            reuse_buffer=True,  # Publisher.put has copied the pixels when it returns
        )
        self._loop = asyncio.get_running_loop()
        self.spawn_thread(self._capture)

    def _capture(self) -> None:
        try:
            self.pump.run(self.stopping)
        except CameraError as exc:
            # Bad spec, missing library, unsupported mode: retrying cannot help.
            self._fail(str(exc))
        except Exception as exc:  # noqa: BLE001 - a dead capture thread must not look alive
            log.exception("%s: capture failed", self.name)
            self._fail(f"{type(exc).__name__}: {exc}")

    def _fail(self, reason: str) -> None:
        self.errors += 1
        self.message = reason
        log.error("%s: %s", self.name, reason)
        self._loop.call_soon_threadsafe(self.request_stop)

    def status(self) -> ModuleStatus:
        st = super().status()
        s = self.pump.stats if hasattr(self, "pump") else None
        if s is not None:
            st.dropped[self.topic] = st.dropped.get(self.topic, 0) + s.dropped
            if st.state == ModuleState.RUNNING and not s.connected and not s.finished:
                st.state = ModuleState.DEGRADED  # no camera (yet, or any more): being retried
            if not self.message:
                warn = f"; {self.pump.rate_warning}" if self.pump.rate_warning else ""
                st.message = s.summary() + warn
        return st
