"""What every camera backend provides: an open camera that yields frames."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from hal.camera.frame import Frame
from hal.camera.spec import CameraSpec
from topics.messages import PixelEncoding


@dataclass
class CameraInfo:
    """What the camera actually delivers (after negotiation), and how it was opened."""

    width: int
    height: int
    fps: float  # nominal frame rate; 0 when unknown
    encoding: PixelEncoding
    description: str = ""
    warnings: list[str] = field(default_factory=list)


class Camera(Protocol):
    """An open camera. `read` blocks until the next frame (devices pace themselves; file
    backends pace themselves to their recorded or requested rate)."""

    spec: CameraSpec
    info: CameraInfo
    dropped: int  # frames the device skipped (sequence gaps), since open

    def read(self, timeout_s: float = 1.0) -> Frame: ...

    def close(self) -> None: ...
