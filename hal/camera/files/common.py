"""Spec parameters shared by the recorded-camera schemes."""

from __future__ import annotations

import math

from hal.camera.spec import Param, ascii_float, choice, flag

#: A playback rate: its period must be a whole number of ns (at least 1) that fits in int64.
FPS_MIN, FPS_MAX = 1e-9, 1e9


def playback_fps(default: float | None = None) -> Param:
    return Param(ascii_float, default, lambda v: math.isfinite(v) and FPS_MIN <= v <= FPS_MAX,
                 f"a positive number from {FPS_MIN:g} to {FPS_MAX:g}")


PARAMS: dict[str, Param] = {
    "fps": playback_fps(),  # even spacing at this rate; default: the sidecar, else the file's
    "loop": flag(False),  # start again at the end instead of ending the stream
    "pace": flag(True),  # 0: deliver frames as fast as they decode (grabs, benchmarks)
    "stamps": choice(("live", "recorded"), "live"),
}
