"""`iidc:GUID?mode=640x480_YUV422&fps=15` through libdc1394 (thesis 4.2: DEXTER's cameras).

GUID is the camera's 64-bit id in hex (as `dexlaunch camera list` prints it); an empty GUID
takes the first camera found. Capture uses libdc1394's DMA ring (`buffers=` frames); a frame
is copied out and its buffer handed back at once. `stamp` is the frame's ring-buffer time
(unix microseconds, from the kernel), frames are numbered from those times like V4L2 ones,
and the shutter's absolute value (auto exposure) is read about once a second.
"""

from __future__ import annotations

import ctypes
import select
from ctypes import POINTER, byref, c_float

import numpy as np

from hal.camera.base import CameraInfo
from hal.camera.errors import CameraDisconnected, CameraNotFound, UnsupportedMode
from hal.camera.frame import Frame
from hal.camera.iidc import binding as b
from hal.camera.iidc import modes as m
from hal.camera.iidc.unpack import encoding_of, unpack
from hal.camera.pacing import StampSequencer
from hal.camera.registry import register_backend
from hal.camera.spec import CameraSpec, Param, ascii_int, positive_float, positive_int

PARAMS = {
    "mode": Param(m.parse_mode, m.VIDEO_MODES[67], None, "a mode such as 640x480_YUV422"),
    "fps": positive_float(15.0),
    "buffers": positive_int(4),
    "unit": Param(ascii_int, 0, lambda v: v >= 0, "a unit number >= 0"),
}
EXPOSURE_EVERY = 15  # frames between shutter reads: each is a bus transaction


def parse_guid(spec: CameraSpec) -> int | None:
    text = spec.target.strip()
    if not text:
        return None
    try:
        return int(text, 16)
    except ValueError:
        raise spec.error(f"iidc:{text}", "the GUID is a hexadecimal number, e.g. 0x00074813000000ab") from None


def supported_modes(lib: ctypes.CDLL, cam: ctypes._Pointer) -> dict[int, list[float]]:
    """mode code -> frame rates, as the camera reports them."""
    vm = b.VideoModes()
    b.check(lib, lib.dc1394_video_get_supported_modes(cam, byref(vm)), "get supported modes")
    out: dict[int, list[float]] = {}
    for code in vm.modes[: vm.num]:
        rates: list[float] = []
        if code in m.VIDEO_MODES:
            fr = b.Framerates()
            if lib.dc1394_video_get_supported_framerates(cam, code, byref(fr)) == b.SUCCESS:
                rates = [m.FRAMERATES[r] for r in fr.framerates[: fr.num] if r in m.FRAMERATES]
        out[int(code)] = rates
    return out


class IIDCCamera:
    def __init__(self, spec: CameraSpec) -> None:
        opts = spec.take(PARAMS)
        guid = parse_guid(spec)
        mode: m.VideoMode = opts["mode"]
        try:
            rate_code = m.framerate_code(opts["fps"])
        except ValueError as exc:
            raise spec.error(f"fps={opts['fps']:g}", str(exc)) from None
        if mode.coding not in m.SUPPORTED_CODINGS:
            raise spec.error(f"mode={mode.name}", "this driver handles YUV422, YUV411, MONO8 and RGB8 modes")
        self.spec = spec
        self.ctx = b.Context()
        self.lib = self.ctx.lib
        self.cam: ctypes._Pointer | None = None
        self.capturing = False
        try:
            self._open(guid, opts["unit"], mode, rate_code, opts["buffers"])
        except BaseException:
            self.close()
            raise
        self.info = CameraInfo(mode.width, mode.height, opts["fps"], encoding_of(mode.coding),
                               f"IIDC {self.vendor} {self.model} guid {self.guid:016x} {mode.name}")
        self.sequencer = StampSequencer(round(1e9 / opts["fps"]))
        self.dropped = 0
        self.frames = 0
        self.exposure_us: float | None = None

    def _open(self, guid: int | None, unit: int, mode: m.VideoMode, rate_code: int, buffers: int) -> None:
        found = self.ctx.enumerate()
        if not found:
            raise CameraNotFound(f"camera {self.spec.text}: libdc1394 found no IIDC camera on any firewire bus (is it plugged in and powered, and are /dev/fw* readable by this user?)")
        ids = [g for g, u in found if guid is None or (g == guid and u == unit)]
        if not ids:
            have = ", ".join(f"{g:016x}/{u}" for g, u in found)
            raise CameraNotFound(f"camera {self.spec.text}: no camera {guid:016x} unit {unit}; found {have}")
        self.guid = ids[0]
        self.cam = self.lib.dc1394_camera_new_unit(self.ctx.handle, self.guid, unit)
        if not self.cam:
            raise CameraNotFound(f"camera {self.spec.text}: cannot open camera {self.guid:016x}")
        self.vendor = (self.cam.contents.vendor or b"").decode(errors="replace")
        self.model = (self.cam.contents.model or b"").decode(errors="replace")
        modes = supported_modes(self.lib, self.cam)
        if mode.code not in modes:
            names = ", ".join(m.mode_name(c) for c in modes)
            raise UnsupportedMode(f"camera {self.spec.text}: {self.model} has no mode {mode.name}; it has {names}")
        fps = m.FRAMERATES[rate_code]
        if fps not in modes[mode.code]:
            rates = ", ".join(f"{r:g}" for r in modes[mode.code])
            raise UnsupportedMode(f"camera {self.spec.text}: {mode.name} runs at {rates} fps, not {fps:g}")
        lib, cam = self.lib, self.cam
        b.check(lib, lib.dc1394_video_set_iso_speed(cam, b.ISO_SPEED_400), "set ISO speed 400")
        b.check(lib, lib.dc1394_video_set_mode(cam, mode.code), f"set mode {mode.name}")
        b.check(lib, lib.dc1394_video_set_framerate(cam, rate_code), f"set {fps:g} fps")
        b.check(lib, lib.dc1394_capture_setup(cam, buffers, b.CAPTURE_FLAGS_DEFAULT), "capture setup")
        self.capturing = True
        b.check(lib, lib.dc1394_video_set_transmission(cam, b.ON), "start transmission")

    def _read_exposure(self) -> None:
        value = c_float()
        if self.lib.dc1394_feature_get_absolute_value(self.cam, b.FEATURE_SHUTTER, byref(value)) == b.SUCCESS:
            self.exposure_us = float(value.value) * 1e6

    def read(self, timeout_s: float = 1.0) -> Frame:
        fd = self.lib.dc1394_capture_get_fileno(self.cam)
        ready, _, _ = select.select([fd], [], [], timeout_s)
        if not ready:
            raise CameraDisconnected(f"camera {self.spec.text}: no frame within {timeout_s:g} s")
        frame_p = POINTER(b.VideoFrame)()
        err = self.lib.dc1394_capture_dequeue(self.cam, b.CAPTURE_POLICY_POLL, byref(frame_p))
        if err != b.SUCCESS or not frame_p:
            raise CameraDisconnected(f"camera {self.spec.text}: dequeue failed: {b.error_text(self.lib, err)}")
        try:
            f = frame_p.contents
            nbytes = int(f.stride * f.size[1]) or int(f.image_bytes)
            buf = np.ctypeslib.as_array(f.image, shape=(min(nbytes, int(f.total_bytes) or nbytes),))
            img, enc = unpack(buf, int(f.size[0]), int(f.size[1]), int(f.color_coding), int(f.stride), int(f.yuv_byte_order))
            stamp_ns = int(f.timestamp) * 1000
        finally:
            self.lib.dc1394_capture_enqueue(self.cam, frame_p)
        if self.frames % EXPOSURE_EVERY == 0:
            self._read_exposure()
        self.frames += 1
        seq, gap = self.sequencer.feed(stamp_ns)
        self.dropped += gap
        return Frame(img, enc, stamp_ns, seq, self.exposure_us)

    def close(self) -> None:
        if self.cam:
            if self.capturing:
                self.lib.dc1394_video_set_transmission(self.cam, b.OFF)
                self.lib.dc1394_capture_stop(self.cam)
                self.capturing = False
            self.lib.dc1394_camera_free(self.cam)
            self.cam = None
        self.ctx.close()


def list_cameras() -> list[dict[str, object]]:
    """Every IIDC camera with its modes and rates (MissingLibrary if libdc1394 is absent)."""
    out: list[dict[str, object]] = []
    with b.Context() as ctx:
        lib = ctx.lib
        for guid, unit in ctx.enumerate():
            cam = lib.dc1394_camera_new_unit(ctx.handle, guid, unit)
            if not cam:
                out.append({"guid": f"{guid:016x}", "unit": unit, "error": "cannot open"})
                continue
            try:
                modes = supported_modes(lib, cam)
                out.append({
                    "guid": f"{guid:016x}", "unit": unit,
                    "vendor": (cam.contents.vendor or b"").decode(errors="replace"),
                    "model": (cam.contents.model or b"").decode(errors="replace"),
                    "modes": {m.mode_name(c): r for c, r in modes.items()},
                })
            finally:
                lib.dc1394_camera_free(cam)
    return out


register_backend("iidc", IIDCCamera)
