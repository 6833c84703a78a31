"""Errors of the camera layer; the node tells them apart to decide whether to retry."""

from __future__ import annotations


class CameraError(RuntimeError):
    """Any camera failure; the message says which camera and what to do."""


class SpecError(CameraError, ValueError):
    """A camera spec that cannot be understood; names the spec and the bad part."""

    def __init__(self, spec: str, part: str, reason: str) -> None:
        super().__init__(f"bad camera spec {spec!r}: {part}: {reason}")
        self.spec = spec
        self.part = part
        self.reason = reason


class CameraNotFound(CameraError):
    """The device, camera or file is not there (now); it may appear later."""


class CameraDisconnected(CameraError):
    """An open camera stopped delivering frames; reopen it."""


class FrameNotDue(CameraDisconnected):
    """A recording's next frame is not due within the read's timeout (a slow fps=, a gap in
    its timing). The camera keeps its place: read again, do not reopen it (which would start
    the recording over)."""


class BadFrame(CameraError):
    """One frame of a recording cannot be decoded (a truncated or foreign file in an image
    folder): the recording skips it, counts it, and plays on."""


class TruncatedRecording(CameraDisconnected):
    """A video file's frame `index` cannot be decoded, though its container says there are
    more. After frames did decode, the recording ends there (or loops from there); before any
    did, the file is not readable (yet) and is reopened like a vanished camera."""

    def __init__(self, message: str, index: int, reason: str) -> None:
        super().__init__(message)
        self.index = index
        self.reason = reason


class EndOfStream(CameraError):
    """A recording played to its end (and does not loop)."""


class UnsupportedMode(CameraError):
    """The camera cannot deliver the requested format, size or rate."""


class MissingLibrary(CameraError):
    """A system library a backend needs is not installed; the message says how to install it."""
