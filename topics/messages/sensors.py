"""Raw sensor messages: camera frames (thesis 4.2) and LIDAR scans (thesis 4.3)."""

from __future__ import annotations

from enum import IntEnum, StrEnum
from typing import ClassVar

from pydantic import Field, model_validator

from topics.messages.base import ArrayF32, ArrayU8, ArrayU16, Message


class PixelEncoding(StrEnum):
    YUYV = "yuyv"  # YUV 4:2:2, Y0 U Y1 V (V4L2 YUYV); shape (h, w, 2)
    UYVY = "uyvy"  # YUV 4:2:2, U Y0 V Y1 (IIDC YUV422); shape (h, w, 2)
    BGR8 = "bgr8"  # shape (h, w, 3)
    MONO8 = "mono8"  # shape (h, w)


CHANNELS = {PixelEncoding.YUYV: 2, PixelEncoding.UYVY: 2, PixelEncoding.BGR8: 3, PixelEncoding.MONO8: 1}


class CameraFrame(Message):
    """One camera image; `stamp` is the capture time (driver timestamp where there is one)."""

    SCHEMA: ClassVar[str] = "dex.CameraFrame"
    camera_id: str
    calibration_id: str = Field(default="", description="calibration file id for this camera")
    encoding: PixelEncoding
    width: int = Field(gt=0)
    height: int = Field(gt=0)
    sequence: int = Field(default=0, ge=0, description="frame counter of the device")
    exposure_us: float | None = Field(default=None, description="exposure time if known, microseconds")
    data: ArrayU8

    @model_validator(mode="after")
    def _check_shape(self) -> CameraFrame:
        ch = CHANNELS[self.encoding]
        want = (self.height, self.width) if ch == 1 else (self.height, self.width, ch)
        if tuple(self.data.shape) != want:
            raise ValueError(f"data shape {tuple(self.data.shape)} != {want} for {self.encoding.value}")
        if ch == 2 and self.width % 2:
            # 4:2:2 pairs the pixels of a row: an odd width is no such frame (every camera
            # detector's cvtColor raised on it, once a frame)
            raise ValueError(f"width {self.width} is odd: {self.encoding.value} needs an even width")
        return self


class RangeFlag(IntEnum):
    """Why a LIDAR range is not a distance (LMS2xx telegram listing, measured value codes)."""

    VALID = 0
    NOT_MEASURABLE = 0x1FFF  # no reflection / out of range
    DAZZLING = 0x1FFE
    OPERATING_OVERFLOW = 0x1FFD
    SIGNAL_TO_NOISE = 0x1FFB
    ERROR_READING_CHANNEL = 0x1FFA
    MEASURED_VALUE_OVERFLOW = 0x1FF7


class LidarScan(Message):
    """One LMS291-S14 scan: 181 ranges and reflectivities at 0.5 deg (thesis 4.3).

    Beam i points at `start_angle + i*resolution` degrees in the scanner's frame, 90 deg = straight
    ahead. An invalid range is NaN in `ranges` and its code is in `flags`.
    """

    SCHEMA: ClassVar[str] = "dex.LidarScan"
    lidar_id: str = "road"
    calibration_id: str = ""
    scan_index: int = Field(default=0, ge=0, description="device scan counter")
    start_angle: float = Field(default=45.0, description="deg, angle of beam 0")
    resolution: float = Field(default=0.5, gt=0.0, description="deg between beams")
    ranges: ArrayF32 = Field(description="m; NaN where flags != 0")
    flags: ArrayU16 = Field(description="RangeFlag code per beam, 0 = valid")
    reflectivity: ArrayU8 = Field(description="0..255 per beam")

    @model_validator(mode="after")
    def _check_lengths(self) -> LidarScan:
        n = len(self.ranges)
        if n == 0:  # the detectors pad and filter along the beams
            raise ValueError("a scan has no beams")
        if len(self.flags) != n or len(self.reflectivity) != n:
            raise ValueError(f"ranges/flags/reflectivity lengths differ: {n}, {len(self.flags)}, {len(self.reflectivity)}")
        return self
