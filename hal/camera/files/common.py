"""Spec parameters shared by the recorded-camera schemes."""

from __future__ import annotations

from hal.camera.spec import Param, choice, flag, positive_float

PARAMS: dict[str, Param] = {
    "fps": positive_float(),  # even spacing at this rate; default: the sidecar, else the file's
    "loop": flag(False),  # start again at the end instead of ending the stream
    "pace": flag(True),  # 0: deliver frames as fast as they decode (grabs, benchmarks)
    "stamps": choice(("live", "recorded"), "live"),
}
