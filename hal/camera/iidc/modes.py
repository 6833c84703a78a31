"""IIDC video modes and frame rates as libdc1394 numbers them (<dc1394/types.h>, video.h).

DEXTER's DFK 21AF04 ran 640x480 YUV 4:2:2 at 15 frames/s (thesis 4.2):
mode 67 (DC1394_VIDEO_MODE_640x480_YUV422) at rate 35 (DC1394_FRAMERATE_15).
"""

from __future__ import annotations

from dataclasses import dataclass

# Colour codings (dc1394color_coding_t).
MONO8, YUV411, YUV422, YUV444, RGB8, MONO16, RGB16, MONO16S, RGB16S, RAW8, RAW16 = range(352, 363)
CODING_NAMES = {MONO8: "MONO8", YUV411: "YUV411", YUV422: "YUV422", YUV444: "YUV444", RGB8: "RGB8",
                MONO16: "MONO16", RGB16: "RGB16", MONO16S: "MONO16S", RGB16S: "RGB16S", RAW8: "RAW8",
                RAW16: "RAW16"}
BYTE_ORDER_UYVY, BYTE_ORDER_YUYV = 800, 801


@dataclass(frozen=True)
class VideoMode:
    code: int  # dc1394video_mode_t
    width: int
    height: int
    coding: int  # dc1394color_coding_t

    @property
    def name(self) -> str:
        return f"{self.width}x{self.height}_{CODING_NAMES[self.coding]}"


_FIXED = [
    (160, 120, YUV444), (320, 240, YUV422), (640, 480, YUV411), (640, 480, YUV422),
    (640, 480, RGB8), (640, 480, MONO8), (640, 480, MONO16), (800, 600, YUV422), (800, 600, RGB8),
    (800, 600, MONO8), (1024, 768, YUV422), (1024, 768, RGB8), (1024, 768, MONO8),
    (800, 600, MONO16), (1024, 768, MONO16), (1280, 960, YUV422), (1280, 960, RGB8),
    (1280, 960, MONO8), (1600, 1200, YUV422), (1600, 1200, RGB8), (1600, 1200, MONO8),
    (1280, 960, MONO16), (1600, 1200, MONO16),
]
#: Fixed-size modes 64..86; 87 is EXIF and 88..95 are Format_7 (scalable, not supported here).
VIDEO_MODES: dict[int, VideoMode] = {64 + i: VideoMode(64 + i, w, h, c) for i, (w, h, c) in enumerate(_FIXED)}
MODE_BY_NAME: dict[str, VideoMode] = {m.name: m for m in VIDEO_MODES.values()}
MODE_EXIF = 87
FORMAT7_MODES = range(88, 96)

#: dc1394framerate_t -> frames per second.
FRAMERATES: dict[int, float] = {32 + i: fps for i, fps in enumerate((1.875, 3.75, 7.5, 15.0, 30.0, 60.0, 120.0, 240.0))}

#: Codings this driver can put on the bus (others need a conversion that is not written).
SUPPORTED_CODINGS = (YUV422, YUV411, MONO8, RGB8)


def mode_name(code: int) -> str:
    if code in VIDEO_MODES:
        return VIDEO_MODES[code].name
    if code == MODE_EXIF:
        return "EXIF"
    if code in FORMAT7_MODES:
        return f"FORMAT7_{code - 88}"
    return f"mode{code}"


def parse_mode(text: str) -> VideoMode:
    """'640x480_YUV422' (case-insensitive) -> its VideoMode; ValueError lists the known names."""
    mode = MODE_BY_NAME.get(text.strip().upper().replace("X", "x", 1))
    if mode is None:
        raise ValueError(f"unknown IIDC mode {text!r}; known: {', '.join(MODE_BY_NAME)}")
    return mode


def framerate_code(fps: float) -> int:
    """The dc1394framerate_t for a rate; ValueError if IIDC has no such fixed rate."""
    for code, rate in FRAMERATES.items():
        if abs(rate - fps) < 1e-6:
            return code
    raise ValueError(f"IIDC has no {fps:g} fps rate; rates: {', '.join(f'{r:g}' for r in FRAMERATES.values())}")
