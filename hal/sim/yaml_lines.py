"""YAML with line numbers: so a bad scenario value is reported as FILE:LINE: reason."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from topics.yamlcheck import construct, yaml_problem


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
        data = construct(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else 0
        raise ScenarioError(path, line, f"not valid YAML: {getattr(exc, 'problem', exc)}") from None
    if bad := yaml_problem(node):  # duplicate keys, aliases that recurse or expand too far
        raise ScenarioError(path, bad.line, f"{bad.dotted}: {bad.message}" if bad.path else bad.message)
    lines: dict[tuple[str, ...], int] = {}
    if node is not None:
        _walk(node, (), lines)
    return data, lines


def _walk(node: yaml.Node, prefix: tuple[str, ...], out: dict[tuple[str, ...], int]) -> None:
    out[prefix] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            path = (*prefix, str(key.value))
            _walk(value, path, out)
            out[path] = key.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _walk(item, (*prefix, str(i)), out)


def line_of(lines: dict[tuple[str, ...], int], loc: tuple[Any, ...]) -> int:
    """The line of the deepest known prefix of a location."""
    key = tuple(str(p) for p in loc)
    while key and key not in lines:
        key = key[:-1]
    return lines.get(key, 1)
