"""YAML loading that remembers where every value came from (file and line).

`dexlaunch check` must name the line of each error (thesis 5.1: DEXLAUNCH launches "the correct
software on each computer", so a wrong manifest has to be easy to fix). PyYAML's composer gives
every node a start mark; we build plain dicts and lists from the nodes ourselves and keep the
marks beside them, in `LocDict.locs` / `LocList.locs`, so they survive the include/overlay merge.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from topics.yamlcheck import duplicate_keys, over_expanded, recursive_alias


@dataclass(frozen=True)
class Loc:
    file: str
    line: int  # 1-based

    def __str__(self) -> str:
        return f"{self.file}:{self.line}"


@dataclass(frozen=True)
class Problem:
    """One error in a manifest: where, which setting, what is wrong, and the offending value."""

    loc: Loc | None
    where: str  # dotted path of the setting, e.g. modules[3].params.rate_hz
    message: str
    value: Any = None
    has_value: bool = False

    def __str__(self) -> str:
        head = f"{self.loc}: " if self.loc else ""
        where = f"{self.where}: " if self.where else ""
        val = f" (value: {self.value!r})" if self.has_value else ""
        return f"{head}{where}{self.message}{val}"


class ManifestError(Exception):
    """Every problem found in a manifest (never only the first)."""

    def __init__(self, problems: list[Problem]) -> None:
        super().__init__("\n".join(str(p) for p in problems))
        self.problems = problems


class LocDict(dict[str, Any]):
    """A mapping with the location of itself (`loc`) and of each of its values (`locs`)."""

    def __init__(self, loc: Loc | None) -> None:
        super().__init__()
        self.loc = loc
        self.locs: dict[str, Loc] = {}


class LocList(list[Any]):
    def __init__(self, loc: Loc | None) -> None:
        super().__init__()
        self.loc = loc
        self.locs: list[Loc] = []


def load_located(path: Path) -> tuple[Any, list[Problem]]:
    """The document at `path` as LocDict/LocList/scalars, and the problems met reading it."""
    name = str(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        return None, [Problem(None, "", f"cannot read {name}: {exc.strerror or exc}")]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        return None, [Problem(Loc(name, line), "", "not UTF-8 text",
                              raw[exc.start:exc.start + 4], True)]
    loader = yaml.SafeLoader(text)
    problems: list[Problem] = []
    try:
        node = loader.get_single_node()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        loc = Loc(name, mark.line + 1) if mark else Loc(name, 1)
        return None, [Problem(loc, "", f"YAML syntax: {exc.problem or exc}")]
    except yaml.YAMLError as exc:
        return None, [Problem(Loc(name, 1), "", f"YAML: {exc}")]
    except RecursionError:
        return None, [Problem(Loc(name, 1), "", "YAML nested too deeply")]
    finally:
        loader.dispose()
    if node is None:
        return LocDict(Loc(name, 1)), []

    def here(n: yaml.Node) -> Loc:
        return Loc(name, n.start_mark.line + 1)

    problems += [Problem(Loc(name, d.line), "", d.message) for d in duplicate_keys(node)]
    # Aliases make the node graph a DAG, or a cycle (`a: &a [*a]`): a cycle would be built
    # for ever and a DAG can expand exponentially ("billion laughs"), so neither is built.
    if bad := recursive_alias(node) or over_expanded(node):
        return None, [Problem(Loc(name, bad.line), "", bad.message), *problems]

    def build(n: yaml.Node) -> Any:
        if isinstance(n, (yaml.MappingNode, yaml.SequenceNode)):
            try:
                return build_collection(n)
            except RecursionError:
                problems.append(Problem(here(n), "", "YAML nested too deeply"))
                return None
        try:
            return loader.construct_object(n, deep=True)
        except yaml.YAMLError as exc:
            problems.append(Problem(here(n), "", f"YAML value: {exc}"))
            return None

    def build_collection(n: yaml.Node) -> Any:
        if isinstance(n, yaml.MappingNode):
            out = LocDict(here(n))
            for knode, vnode in n.value:
                if not isinstance(knode, yaml.ScalarNode):
                    problems.append(Problem(here(knode), "", "mapping keys must be text"))
                    continue
                try:
                    key = loader.construct_object(knode, deep=True)
                except yaml.YAMLError as exc:
                    problems.append(Problem(here(knode), "", f"YAML key: {exc}"))
                    continue
                if not isinstance(key, str):
                    problems.append(Problem(here(knode), "", "mapping keys must be text",
                                            key, True))
                    key = str(key)
                out[key] = build(vnode)
                out.locs[key] = here(vnode)
            return out
        seq = LocList(here(n))
        for item in n.value:
            seq.append(build(item))
            seq.locs.append(here(item))
        return seq

    return build(node), problems


def locate(tree: Any, path: tuple[Any, ...]) -> Loc | None:
    """The location of the value at `path` (pydantic's error `loc`), or of its nearest parent."""
    best: Loc | None = getattr(tree, "loc", None)
    node = tree
    for part in path:
        if isinstance(node, LocDict) and isinstance(part, str) and part in node:
            best = node.locs.get(part, best)
            node = node[part]
        elif isinstance(node, LocList) and isinstance(part, int) and 0 <= part < len(node):
            best = node.locs[part]
            node = node[part]
        else:
            break
    return best


def dotted(path: tuple[Any, ...]) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out
