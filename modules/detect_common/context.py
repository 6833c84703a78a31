"""The Road Tracker's road context as the detectors use it (thesis 6, 8.4); it may be absent."""

from __future__ import annotations

from pathlib import Path

import yaml

from modules.lanegeom import Fit, from_line_fit
from topics.messages.lines import RoadContext


def predicted_fits(ctx: RoadContext | None) -> list[Fit]:
    """The predicted lane lines, or none without a context."""
    return [] if ctx is None else [from_line_fit(f) for f in ctx.predicted_lines]


def is_straight(ctx: RoadContext | None) -> bool:
    return bool(ctx is not None and ctx.straight)


class ContextFileError(ValueError):
    """A road-context YAML that cannot be used; the message names the file and the field."""


def load_context(path: str | Path) -> RoadContext:
    """A RoadContext from YAML: the message's fields (predicted_lines, straight, lane_width...).

    `stamp` defaults to 0. Errors name the file, the line of the document and the bad value.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ContextFileError(f"{path}: cannot read: {exc.strerror}") from exc
    try:
        doc = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark else "?"
        raise ContextFileError(f"{path}:{line}: not valid YAML") from exc
    if not isinstance(doc, dict):
        raise ContextFileError(f"{path}:1: expected a mapping of RoadContext fields, got {type(doc).__name__}")
    doc.setdefault("stamp", 0)
    try:
        return RoadContext.model_validate(doc)
    except ValueError as exc:
        first = exc.errors()[0] if hasattr(exc, "errors") else {"loc": (), "msg": str(exc), "input": ""}
        loc = ".".join(str(p) for p in first["loc"])
        key = str(first["loc"][0]) if first["loc"] else ""
        line = _line_of(text, key)
        raise ContextFileError(f"{path}:{line}: {loc}: {first['msg']} (got {first.get('input')!r})") from None


def _line_of(text: str, key: str) -> int | str:
    for n, line in enumerate(text.splitlines(), 1):
        if key and line.lstrip().startswith(f"{key}:"):
            return n
    return "?"
