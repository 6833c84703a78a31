"""Backends by spec scheme. Others register theirs without editing this package:

    from hal.camera import register_backend
    register_backend("sim", open_sim_camera)   # factory(spec: CameraSpec) -> Camera

A scheme with no registered backend is looked up once as a module, `hal.sim.camera_backend`
for `sim:` (`_LAZY`), whose import is expected to call `register_backend`.
"""

from __future__ import annotations

import importlib
import threading
from collections.abc import Callable

from hal.camera.base import Camera
from hal.camera.errors import SpecError
from hal.camera.spec import CameraSpec, parse_spec

Factory = Callable[[CameraSpec], Camera]

_BACKENDS: dict[str, Factory] = {}
_LOCK = threading.Lock()
_LAZY = {
    "v4l2": "hal.camera.v4l2.backend",
    "iidc": "hal.camera.iidc.backend",
    "file": "hal.camera.files.video",
    "images": "hal.camera.files.images",
    "sim": "hal.sim.camera_backend",
}


def register_backend(scheme: str, factory: Factory) -> None:
    """Make `scheme:` specs open with `factory`; a later registration replaces an earlier one."""
    if not scheme.isidentifier() or scheme.lower() != scheme:
        raise ValueError(f"camera scheme {scheme!r} must be lower-case letters, digits and _")
    with _LOCK:
        _BACKENDS[scheme] = factory


def schemes() -> list[str]:
    """Schemes that can be opened (registered, or known to load on demand)."""
    return sorted(set(_BACKENDS) | set(_LAZY))


def backend_for(spec: CameraSpec) -> Factory:
    factory = _BACKENDS.get(spec.scheme)
    if factory is None and spec.scheme in _LAZY:
        try:
            importlib.import_module(_LAZY[spec.scheme])
        except ModuleNotFoundError as exc:
            raise spec.error(f"{spec.scheme}:", f"its backend module {exc.name} is not installed") from None
        factory = _BACKENDS.get(spec.scheme)
    if factory is None:
        raise spec.error(f"{spec.scheme}:", "unknown camera scheme; known: " + ", ".join(schemes()))
    return factory


def open_camera(spec: str | CameraSpec) -> Camera:
    """Open the camera a spec names. Raises SpecError, CameraNotFound, UnsupportedMode,
    MissingLibrary (all CameraError) with messages that say what to do."""
    parsed = parse_spec(spec) if isinstance(spec, str) else spec
    if not isinstance(parsed, CameraSpec):
        raise SpecError(str(spec), "(type)", "expected a spec string")
    return backend_for(parsed)(parsed)
