"""Cameras (thesis 4.2): V4L2, IIDC firewire and recorded files behind one interface.

    cam = open_camera("v4l2:/dev/video0?width=640&height=480&fps=15&format=YUYV")
    frame = cam.read()            # Frame: data, encoding, stamp_ns, sequence, exposure_us
    bgr = to_bgr(frame.data, frame.encoding)

Backends are found by the spec's scheme (hal.camera.registry); `register_backend` adds one.
"""

from hal.camera.base import Camera, CameraInfo
from hal.camera.convert import convert, from_bgr, to_bgr
from hal.camera.errors import (
    CameraDisconnected,
    CameraError,
    CameraNotFound,
    EndOfStream,
    MissingLibrary,
    SpecError,
    UnsupportedMode,
)
from hal.camera.frame import Frame, to_message
from hal.camera.registry import open_camera, register_backend, schemes
from hal.camera.spec import CameraSpec, parse_spec

__all__ = [
    "Camera", "CameraDisconnected", "CameraError", "CameraInfo", "CameraNotFound", "CameraSpec",
    "EndOfStream", "Frame", "MissingLibrary", "SpecError", "UnsupportedMode", "convert",
    "from_bgr", "open_camera", "parse_spec", "register_backend", "schemes", "to_bgr", "to_message",
]
