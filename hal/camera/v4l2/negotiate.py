"""Pure V4L2 format negotiation: what was asked, what the driver granted, what to do.

A driver may silently grant something else than it was asked for (another size, the nearest
frame rate, another pixel format). Size and pixel format matter to everything downstream (the
calibration is for one size, the bus encoding follows the format), so a mismatch there is an
error; a different frame rate only earns a warning, because the node reports the real rate.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from topics.messages import PixelEncoding

#: V4L2 pixel formats this backend can put on the bus, and how they arrive from OpenCV.
#: MJPG is decoded by OpenCV to BGR; the others come raw (CAP_PROP_CONVERT_RGB off).
FOURCC_ENCODING: dict[str, PixelEncoding] = {
    "YUYV": PixelEncoding.YUYV,
    "UYVY": PixelEncoding.UYVY,
    "GREY": PixelEncoding.MONO8,
    "MJPG": PixelEncoding.BGR8,
}

FPS_TOLERANCE = 0.05  # relative; 15 asked and 14.985 granted (15000/1001) is fine


@dataclass(frozen=True)
class VideoFormat:
    """A format; None in a request means "whatever the driver gives"."""

    fourcc: str | None = None
    width: int | None = None
    height: int | None = None
    fps: float | None = None


@dataclass
class Decision:
    granted: VideoFormat
    encoding: PixelEncoding | None
    error: str | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.error is None


def fourcc_to_str(code: int) -> str:
    """OpenCV's CAP_PROP_FOURCC (a little-endian int, read back as a float) to 'YUYV'."""
    code = int(code) & 0xFFFFFFFF
    return "".join(chr((code >> (8 * i)) & 0xFF) for i in range(4)).rstrip("\x00 ")


def fourcc_to_int(text: str) -> int:
    if len(text) != 4:
        raise ValueError(f"a FOURCC has 4 characters, not {text!r}")
    return sum(ord(c) << (8 * i) for i, c in enumerate(text))


def negotiate(requested: VideoFormat, granted: VideoFormat, fps_tolerance: float = FPS_TOLERANCE) -> Decision:
    """Compare a request with what the driver reports after setting it."""
    warnings: list[str] = []
    fourcc = granted.fourcc or ""
    encoding = FOURCC_ENCODING.get(fourcc)
    decision = Decision(granted, encoding, None, warnings)
    if requested.fourcc and fourcc != requested.fourcc:
        decision.error = f"format {requested.fourcc} was asked but the driver gave {fourcc or 'none'}"
        return decision
    if encoding is None:
        known = ", ".join(FOURCC_ENCODING)
        decision.error = f"pixel format {fourcc or '(none)'} is not supported; use one of {known}"
        return decision
    asked_size = (requested.width, requested.height)
    got_size = (granted.width, granted.height)
    if any(a is not None and a != g for a, g in zip(asked_size, got_size, strict=True)):
        w = requested.width or granted.width
        h = requested.height or granted.height
        decision.error = f"size {w}x{h} was asked but the driver gave {granted.width}x{granted.height}"
        return decision
    if not granted.width or not granted.height:
        decision.error = "the driver reports no frame size"
        return decision
    if requested.fps:
        if not granted.fps:
            warnings.append(f"{requested.fps:g} fps asked; the driver does not report its rate")
        elif abs(granted.fps - requested.fps) > fps_tolerance * requested.fps:
            warnings.append(f"{requested.fps:g} fps asked; the driver gave {granted.fps:g} fps")
    return decision
