"""The Road Tracker's road context as the detectors use it (thesis 6, 8.4); it may be absent."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from modules.lanegeom import Fit, from_line_fit
from topics.messages.lines import LineFit, RoadContext
from topics.yamlcheck import yaml_problem


def predicted_fits(ctx: RoadContext | None) -> list[Fit]:
    """The predicted lane lines, or none without a context."""
    return [] if ctx is None else [from_line_fit(f) for f in ctx.predicted_lines]


def is_straight(ctx: RoadContext | None) -> bool:
    return bool(ctx is not None and ctx.straight)


class ContextFileError(ValueError):
    """A road-context YAML that cannot be used; the message names the file and the field."""


def load_context(path: str | Path) -> RoadContext:
    """A RoadContext from YAML: the message's fields (predicted_lines, straight, lane_width...).

    `stamp` defaults to 0. Unknown fields, duplicate keys and numbers that are not finite are
    refused. Errors name the file, the line of the bad value (inside lists too) and the value.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ContextFileError(f"{path}: cannot read: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise ContextFileError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark else "?"
        raise ContextFileError(f"{path}:{line}: not valid YAML: {getattr(exc, 'problem', None) or exc}") from None
    if bad := yaml_problem(root):  # duplicate keys, aliases that recurse or expand too far
        raise ContextFileError(f"{path}:{bad.line}: {bad.message}")
    lines: dict[tuple[object, ...], int] = {}
    doc = {} if root is None else _build(root, (), lines, path)
    if not isinstance(doc, dict):
        raise ContextFileError(f"{path}:1: expected a mapping of RoadContext fields, got {type(doc).__name__}")
    doc.setdefault("stamp", 0)
    try:
        ctx = RoadContext.model_validate(doc, extra="forbid")
    except ValidationError as exc:
        first = exc.errors()[0]
        loc = tuple(first["loc"])
        msg = first["msg"]
        if first["type"] == "extra_forbidden":
            msg = "unknown field" + (f"; RoadContext has {', '.join(RoadContext.model_fields)}" if len(loc) == 1
                                     else f"; a line has {', '.join(LineFit.model_fields)}")
        raise ContextFileError(f"{path}:{_line(lines, loc)}: {_dotted(loc)}: {msg} (got {first.get('input')!r})") from None
    return ctx


def _build(node: yaml.Node, at: tuple[object, ...], lines: dict[tuple[object, ...], int], path: Path) -> Any:
    """Plain Python values from the composed YAML, with the line of every value in `lines`."""
    lines[at] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        out: dict[Any, Any] = {}
        for knode, vnode in node.value:
            key = _scalar(knode, path)
            if not isinstance(key, str):
                raise ContextFileError(f"{path}:{knode.start_mark.line + 1}: field names must be text, got {key!r}")
            out[key] = _build(vnode, (*at, key), lines, path)
            lines[(*at, key)] = knode.start_mark.line + 1  # the key's line, where a block value starts below
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_build(item, (*at, k), lines, path) for k, item in enumerate(node.value)]
    return _scalar(node, path)


def _scalar(node: yaml.Node, path: Path) -> Any:
    try:
        return yaml.constructor.SafeConstructor().construct_object(node, deep=True)
    except (yaml.YAMLError, ValueError) as exc:
        raise ContextFileError(f"{path}:{node.start_mark.line + 1}: not a valid value: {exc}") from None


def _line(lines: dict[tuple[object, ...], int], loc: tuple[object, ...]) -> int | str:
    """The line of the value at pydantic's `loc`, or of its nearest parent that is in the file."""
    for n in range(len(loc), -1, -1):
        if loc[:n] in lines:
            return lines[loc[:n]]
    return "?"


def _dotted(loc: tuple[object, ...]) -> str:
    return ".".join(str(p) for p in loc)


