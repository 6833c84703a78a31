"""YAML with line numbers: so a bad scenario value is reported as FILE:LINE: reason."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names the file, line and value."""

    def __init__(self, path: str | Path, line: int, reason: str) -> None:
        self.path, self.line, self.reason = str(path), line, reason
        super().__init__(f"{path}:{line}: {reason}")


def load_yaml_with_lines(path: Path) -> tuple[Any, dict[tuple[str, ...], int]]:
    """The document and a map from key path (as strings) to its 1-based line."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError(path, 0, f"cannot read: {exc.strerror}") from None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else 0
        raise ScenarioError(path, line, f"not valid YAML: {getattr(exc, 'problem', exc)}") from None
    lines: dict[tuple[str, ...], int] = {}
    if node is not None:
        _walk(node, (), lines, path)
    return data, lines


def _walk(node: yaml.Node, prefix: tuple[str, ...], out: dict[tuple[str, ...], int], file: Path) -> None:
    out[prefix] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        first: dict[str, int] = {}
        for key, value in node.value:
            path = (*prefix, str(key.value))
            line = key.start_mark.line + 1
            # PyYAML keeps the last of two equal keys; a second `speed:` is almost always an
            # edit that forgot the first, so it is an error (as in dexlaunch/manifest/yamlloc.py).
            if path[-1] in first:
                where = ".".join(path)
                raise ScenarioError(file, line, f"{where}: duplicate key; first given at line {first[path[-1]]}")
            first[path[-1]] = line
            _walk(value, path, out, file)
            out[path] = line
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _walk(item, (*prefix, str(i)), out, file)


def line_of(lines: dict[tuple[str, ...], int], loc: tuple[Any, ...]) -> int:
    """The line of the deepest known prefix of a location."""
    key = tuple(str(p) for p in loc)
    while key and key not in lines:
        key = key[:-1]
    return lines.get(key, 1)
