"""Checks of composed YAML that every YAML reader of the stack makes before it walks the values.

- Duplicate keys: PyYAML keeps the last of two equal keys silently; a second `speed:` in a
  manifest, a calibration, a scenario or a `dexlaunch pub` message is almost always an edit that
  forgot the first, so every reader refuses it with both lines.
- A value that contains itself through an alias (`a: &x [*x]`): PyYAML builds a list that holds
  itself, and any walk of it recurses for ever.
- Aliases that expand too far ("billion laughs": nine aliases of nine aliases ...): PyYAML shares
  the objects, but a walk that visits every value (line maps, pydantic) is exponential.

It lives in `topics` because every package may import `topics` and `topics` imports nothing of
ours (docs/conventions.md). The walks are iterative, so a deeply nested file cannot overflow the
stack, and visit every node once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import yaml

MAX_VALUES = 1_000_000  # values in one document, counting every expansion of an alias


@dataclass(frozen=True)
class YamlProblem:
    """Where (1-based line and column) and what; `path` leads to a duplicate key."""

    line: int
    column: int
    message: str
    kind: str  # "duplicate", "recursive" or "expansion"
    path: tuple[str | int, ...] = ()

    @property
    def dotted(self) -> str:
        return ".".join(str(p) for p in self.path)


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def duplicate_keys(root: yaml.Node | None) -> list[YamlProblem]:
    """Every duplicate key under `root`, in the order they appear in the file.

    Keys are compared as written (the scalar's text), so `a:` and `'a':` are the same key.
    Keys that are not scalars are left to the reader, which refuses them in its own words.
    """
    found: list[YamlProblem] = []
    seen: set[int] = set()
    stack: list[tuple[yaml.Node, tuple[str | int, ...]]] = [] if root is None else [(root, ())]
    while stack:
        node, path = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        below: list[tuple[yaml.Node, tuple[str | int, ...]]] = []
        if isinstance(node, yaml.MappingNode):
            first: dict[str, yaml.Mark] = {}
            for knode, vnode in node.value:
                key = str(knode.value) if isinstance(knode, yaml.ScalarNode) else "?"
                mark = knode.start_mark
                if key in first and key != "?":
                    found.append(YamlProblem(
                        mark.line + 1, mark.column + 1,
                        f"duplicate key {key!r}; first given at line {first[key].line + 1}",
                        "duplicate", (*path, key)))
                first.setdefault(key, mark)
                below.append((vnode, (*path, key)))
        elif isinstance(node, yaml.SequenceNode):
            below = [(item, (*path, i)) for i, item in enumerate(node.value)]
        # Depth first in document order: an alias's duplicates are named by its anchor's path.
        stack.extend(reversed(below))
    return sorted(found, key=lambda p: (p.line, p.column))


def recursive_alias(root: yaml.Node | None) -> YamlProblem | None:
    """A value that contains itself through an alias (`&a [*a]`), or None."""
    open_nodes: set[int] = set()
    done: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [] if root is None else [(root, True)]
    while stack:
        node, entering = stack.pop()
        if not entering:
            open_nodes.discard(id(node))
            done.add(id(node))
        elif id(node) in open_nodes:
            mark = node.start_mark
            return YamlProblem(mark.line + 1, mark.column + 1,
                               "recursive alias: a value that contains itself", "recursive")
        elif id(node) not in done:
            open_nodes.add(id(node))
            stack.append((node, False))
            stack.extend((n, True) for n in _children(node))
    return None


def over_expanded(root: yaml.Node | None, max_values: int = MAX_VALUES) -> YamlProblem | None:
    """The innermost value that counts more than `max_values` values once its aliases are
    expanded, or None. `root` must hold no recursive alias (check that first)."""
    size: dict[int, int] = {}
    stack: list[tuple[yaml.Node, bool]] = [] if root is None else [(root, True)]
    while stack:
        node, entering = stack.pop()
        if id(node) in size:
            continue
        kids = _children(node)
        if entering:
            stack.append((node, False))
            stack.extend((n, True) for n in kids if id(n) not in size)
            continue
        total = 1 + sum(size[id(n)] for n in kids)
        size[id(node)] = total
        if total > max_values:  # the first one finished is the innermost
            mark = node.start_mark
            return YamlProblem(mark.line + 1, mark.column + 1,
                               f"more than {max_values} values (aliases expanding too far)",
                               "expansion")
    return None


def construct(node: yaml.Node | None) -> Any:
    """The value of a composed document, as `yaml.safe_load` gives it, without parsing the text
    a second time (readers compose first, for these checks and for line numbers)."""
    return None if node is None else yaml.SafeLoader("").construct_document(node)


def yaml_problem(root: yaml.Node | None, max_values: int = MAX_VALUES) -> YamlProblem | None:
    """The first problem of the three kinds above, or None: what a reader that stops at the
    first error needs (recursion and expansion first, as a reader cannot walk past them)."""
    return (recursive_alias(root) or over_expanded(root, max_values)
            or next(iter(duplicate_keys(root)), None))
