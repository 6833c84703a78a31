"""Camera specs: the URI-like strings of the manifest that say which camera to open.

    v4l2:/dev/video0?width=640&height=480&fps=15&format=YUYV
    iidc:0x00074813000000ab?mode=640x480_YUV422&fps=15
    file:drive.avi?fps=15&loop=1
    images:frames/*.png?fps=10
    sim:front_center

`scheme:target?key=value&...`. Parsing is pure; each backend states the parameters it takes
with `take()`, which checks names, types and ranges and names the bad part in its error.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import parse_qsl

from hal.camera.errors import SpecError


@dataclass(frozen=True)
class CameraSpec:
    """A parsed spec; `text` is the original string, kept for error messages."""

    scheme: str
    target: str
    query: dict[str, str] = field(default_factory=dict)
    text: str = ""

    def error(self, part: str, reason: str) -> SpecError:
        return SpecError(self.text, part, reason)

    def take(self, params: dict[str, Param]) -> dict[str, Any]:
        """The query converted by `params` (name -> Param); unknown names are an error."""
        unknown = sorted(set(self.query) - set(params))
        if unknown:
            known = ", ".join(sorted(params)) or "none"
            raise self.error(f"{unknown[0]}=", f"unknown parameter for {self.scheme} (takes {known})")
        out: dict[str, Any] = {}
        for name, p in params.items():
            raw = self.query.get(name)
            out[name] = p.default if raw is None else p.convert(self, name, raw)
        return out


@dataclass(frozen=True)
class Param:
    """One query parameter: a converter (str -> value) and a default."""

    kind: Callable[[str], Any]
    default: Any = None
    check: Callable[[Any], bool] | None = None
    expect: str = ""

    def convert(self, spec: CameraSpec, name: str, raw: str) -> Any:
        try:
            value = self.kind(raw)
        except (TypeError, ValueError):
            raise spec.error(f"{name}={raw!r}", f"expected {self.expect or self.kind.__name__}") from None
        if self.check is not None and not self.check(value):
            raise spec.error(f"{name}={raw!r}", f"expected {self.expect}")
        return value


# int() and float() also read "1_5" as 15, spaces ("15+" in a query is "15 "), signs and
# non-ASCII digits ("١٥"); a spec or sidecar number is plain ASCII digits only.
_INT = re.compile(r"[0-9]+")
_FLOAT = re.compile(r"([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?")


def ascii_int(raw: str) -> int:
    if not _INT.fullmatch(raw):
        raise ValueError(raw)
    return int(raw)


def ascii_float(raw: str) -> float:
    if not _FLOAT.fullmatch(raw):
        raise ValueError(raw)
    return float(raw)


def positive_int(default: int | None = None) -> Param:
    return Param(ascii_int, default, lambda v: v > 0, "a positive integer")


def positive_float(default: float | None = None) -> Param:
    # "1e400" reads as inf; it is no usable value, and nor would "inf" or "nan" be.
    return Param(ascii_float, default, lambda v: math.isfinite(v) and v > 0.0,
                 "a positive number (not inf or nan)")


_BOOLS = {"1": True, "true": True, "yes": True, "0": False, "false": False, "no": False}


def _bool(raw: str) -> bool:
    value = _BOOLS.get(raw.lower())
    if value is None:
        raise ValueError(raw)
    return value


def flag(default: bool = False) -> Param:
    return Param(_bool, default, None, "0 or 1")


def choice(options: tuple[str, ...], default: str | None = None, upper: bool = False) -> Param:
    def kind(raw: str) -> str:
        return raw.upper() if upper else raw

    return Param(kind, default, lambda v: v in options, "one of " + "|".join(options))


def parse_spec(text: str) -> CameraSpec:
    """`scheme:target?query` -> CameraSpec, or SpecError naming the bad part."""
    if not isinstance(text, str) or not text.strip():
        raise SpecError(str(text), "(empty)", "a camera spec looks like v4l2:/dev/video0?fps=15")
    scheme, sep, rest = text.partition(":")
    if not sep or not scheme:
        raise SpecError(text, text, "no scheme; expected SCHEME:TARGET, e.g. v4l2:/dev/video0")
    if not scheme.isidentifier() or scheme.lower() != scheme:
        raise SpecError(text, f"{scheme}:", "scheme must be lower-case letters, digits and _")
    target, _, qs = rest.partition("?")
    query: dict[str, str] = {}
    if qs:
        try:
            pairs = parse_qsl(qs, keep_blank_values=True, strict_parsing=True)
        except ValueError:
            raise SpecError(text, f"?{qs}", "query must be key=value pairs joined by &") from None
        for key, value in pairs:
            if key in query:
                raise SpecError(text, f"{key}=", "given twice")
            query[key] = value
    return CameraSpec(scheme=scheme, target=target, query=query, text=text)
