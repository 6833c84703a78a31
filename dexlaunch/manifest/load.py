"""Load a manifest and check everything before any process starts (thesis 5.1).

Collects every problem, each with file:line and the offending value: YAML syntax, schema
(pydantic errors mapped back to lines), duplicate names, unknown computers, unknown topics in
remaps and timeouts, missing entry points, and parameters checked against each module's own
`Params` model.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from dexlaunch.manifest.model import Computer, Manifest, ModuleSpec, Recorder
from dexlaunch.manifest.overlay import apply_defaults, load_tree
from dexlaunch.manifest.yamlloc import LocDict, ManifestError, Problem, dotted, locate


def pydantic_problems(exc: ValidationError, tree: Any, prefix: tuple[Any, ...] = ()
                      ) -> list[Problem]:
    out = []
    for err in exc.errors():
        path = (*prefix, *err["loc"])
        has_value = err["type"] != "missing"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = "unknown setting"
        out.append(Problem(locate(tree, path), dotted(path), msg, err.get("input"), has_value))
    return out


def _duplicates(names: list[tuple[str, tuple[Any, ...]]], what: str, tree: Any) -> list[Problem]:
    seen: dict[str, tuple[Any, ...]] = {}
    out = []
    for name, path in names:
        if name in seen:
            first = locate(tree, seen[name])
            out.append(Problem(locate(tree, path), dotted(path), f"duplicate {what} name; "
                               f"first defined at {first}", name, True))
        else:
            seen[name] = path
    return out


Placed = list[tuple[ModuleSpec, tuple[Any, ...]]]
PARTS: dict[str, type[BaseModel]] = {"computers": Computer, "modules": ModuleSpec,
                                     "recorders": Recorder}


def validate_parts(tree: LocDict) -> tuple[Manifest | None, Placed, list[Problem]]:
    """Validate each computer, module and recorder on its own, so one bad entry hides nothing.

    Returns the manifest of the good entries, each module with its path in the tree (recorders
    point at their entry), and the problems.
    """
    problems: list[Problem] = []
    good: dict[str, list[Any]] = {}
    placed: Placed = []
    for key, model in PARTS.items():
        items = tree.get(key, [])
        good[key] = []
        if not isinstance(items, list):
            problems.append(Problem(locate(tree, (key,)), key, "must be a list", items, True))
            continue
        for i, item in enumerate(items):
            try:
                obj = model.model_validate(item)
            except ValidationError as exc:
                problems += pydantic_problems(exc, tree, (key, i))
                continue
            good[key].append(obj)
            if isinstance(obj, ModuleSpec):
                placed.append((obj, (key, i)))
            elif isinstance(obj, Recorder):
                placed.append((obj.as_module(), (key, i)))
    head = {k: v for k, v in tree.items() if k not in PARTS}
    if tree.get("computers") and not good["computers"]:
        good["computers"] = list(tree["computers"])  # re-reported below; keeps lines right
    try:
        man = Manifest.model_validate({**head, **good})
    except ValidationError as exc:
        parts_bad = [e for e in pydantic_problems(exc, tree) if e.where.split("[")[0]
                     not in PARTS or e.where in PARTS]
        return None, placed, problems + parts_bad
    return man, placed, problems


def check_structure(placed: Placed, tree: Any) -> list[Problem]:
    from topics import registry

    problems: list[Problem] = []
    mods = placed
    comps = [(i, c) for i, c in enumerate(tree.get("computers") or [])
             if isinstance(c, dict) and isinstance(c.get("name"), str)]
    problems += _duplicates([(c["name"], ("computers", i, "name")) for i, c in comps],
                            "computer", tree)
    problems += _duplicates([(m.name, (*p, "name") if p[0] == "modules" else (*p, "computer"))
                             for m, p in mods], "module", tree)
    hosts = [(h, ("computers", i, "hostnames", j)) for i, c in comps
             for j, h in enumerate(c.get("hostnames") or []) if isinstance(h, str)]
    problems += _duplicates(hosts, "host", tree)
    known = list(dict.fromkeys(c["name"] for _i, c in comps))
    for m, path in mods:
        if m.computer not in known:
            p = (*path, "computer")
            problems.append(Problem(locate(tree, p), dotted(p), "unknown computer; known: "
                                    + ", ".join(known), m.computer, True))
        for what, keys in (("timeouts", m.timeouts), ("remap", m.remap)):
            for key in keys:
                try:
                    registry.lookup(key)
                except registry.UnknownTopic:
                    p = (*path, what, key)
                    problems.append(Problem(locate(tree, p), dotted(p),
                                            "unknown topic (not in topics/registry.py)", key, True))
    return problems


def check_entries(placed: Placed, tree: Any) -> tuple[list[Problem], list[str]]:
    """Import each entry point and validate its parameters; also the list of missing entries."""
    from topics.runtime import EntryError, Module, load_entry

    # Modules run as `python -m topics.runtime` from this directory, which puts it on their path.
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    problems: list[Problem] = []
    missing: list[str] = []
    for m, path in placed:
        p = (*path, "entry") if path[0] == "modules" else path
        try:
            cls = load_entry(m.entry)
        except EntryError as exc:
            missing.append(m.entry)
            problems.append(Problem(locate(tree, p), dotted(p),
                                    f"missing entry point of module {m.name!r}: {exc}",
                                    m.entry, True))
            continue
        if not (isinstance(cls, type) and issubclass(cls, Module)):
            problems.append(Problem(locate(tree, p), dotted(p),
                                    "not a topics.runtime.Module subclass", m.entry, True))
            continue
        try:
            cls.Params.model_validate(m.params)
        except ValidationError as exc:
            prefix = (*path, "params")
            problems += pydantic_problems(exc, tree, prefix)
    return problems, missing


def load_manifest(path: str | Path, *, entries: bool = True) -> Manifest:
    """The validated manifest at `path`; ManifestError lists every problem found."""
    path = Path(path)
    problems: list[Problem] = []
    tree: LocDict = load_tree(path, problems)
    if problems and not tree:
        raise ManifestError(problems)
    apply_defaults(tree)
    man, placed, found = validate_parts(tree)
    problems += found
    problems += check_structure(placed, tree)
    if entries:
        problems += check_entries(placed, tree)[0]
    if problems or man is None:
        raise ManifestError(problems)
    return man
