"""A frame as a backend delivers it, and its bus message (thesis 4.2: 640x480 YUV 4:2:2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topics.messages import CameraFrame, PixelEncoding


@dataclass
class Frame:
    """One image: pixels in `encoding`, capture time in wall-clock ns, the device's counter."""

    data: np.ndarray
    encoding: PixelEncoding
    stamp_ns: int
    sequence: int
    exposure_us: float | None = None

    @property
    def height(self) -> int:
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        return int(self.data.shape[1])


def to_message(frame: Frame, camera_id: str, calibration_id: str = "", source: str = "") -> CameraFrame:
    """The bus message of a frame; pixels are not copied or scanned."""
    return CameraFrame(
        stamp=frame.stamp_ns,
        source=source,
        camera_id=camera_id,
        calibration_id=calibration_id,
        encoding=frame.encoding,
        width=frame.width,
        height=frame.height,
        sequence=frame.sequence,
        exposure_us=frame.exposure_us,
        data=frame.data,
    )
