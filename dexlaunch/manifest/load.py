"""Load a manifest and check everything before any process starts (thesis 5.1).

Collects every problem, each with file:line and the offending value: YAML syntax, schema
(pydantic errors mapped back to lines), duplicate names, unknown computers, unknown topics in
remaps and timeouts, missing entry points, and parameters checked against each module's own
`Params` model.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from dexlaunch.manifest.entries import Finding, check_request, error_findings, module_request
from dexlaunch.manifest.model import Computer, Manifest, ModuleSpec, Recorder
from dexlaunch.manifest.overlay import apply_defaults, load_tree
from dexlaunch.manifest.yamlloc import LocDict, ManifestError, Problem, dotted, locate


def pydantic_problems(exc: ValidationError, tree: Any, prefix: tuple[Any, ...] = ()
                      ) -> list[Problem]:
    return [located(tree, prefix, f) for f in error_findings(exc)]


def located(tree: Any, path: tuple[Any, ...], f: Finding) -> Problem:
    """A finding at `path` + its own path, with the file:line of the tree."""
    full = (*path, *f.rel)
    return Problem(locate(tree, full), dotted(full), f.message, f.value, f.has_value)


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
    not_lists = {k for k in PARTS if k in tree and not isinstance(tree[k], list)}
    if isinstance(tree.get("computers"), list) and tree["computers"] and not good["computers"]:
        good["computers"] = list(tree["computers"])  # re-reported below; keeps lines right
    try:
        man = Manifest.model_validate({**head, **good})
    except ValidationError as exc:
        parts_bad = [e for e in pydantic_problems(exc, tree) if (e.where.split("[")[0]
                     not in PARTS or e.where in PARTS) and e.where not in not_lists]
        return None, placed, problems + parts_bad
    return man, placed, problems


def check_structure(placed: Placed, tree: Any) -> list[Problem]:
    """Duplicate names and hosts, unknown computers (topics are checked in entries.py)."""
    problems: list[Problem] = []
    mods = placed
    comps = [(i, c) for i, c in enumerate(tree.get("computers") or [])
             if isinstance(c, dict) and isinstance(c.get("name"), str)] \
        if isinstance(tree.get("computers"), list) else []
    problems += _duplicates([(c["name"], ("computers", i, "name")) for i, c in comps],
                            "computer", tree)
    problems += _duplicates([(m.name, (*p, "name") if p[0] == "modules" else (*p, "computer"))
                             for m, p in mods], "module", tree)
    hosts = [(h, ("computers", i, "hostnames", j)) for i, c in comps
             if isinstance(c.get("hostnames"), list)
             for j, h in enumerate(c["hostnames"]) if isinstance(h, str)]
    problems += _duplicates(hosts, "host", tree)
    known = list(dict.fromkeys(c["name"] for _i, c in comps))
    for m, path in mods:
        if m.computer not in known:
            p = (*path, "computer")
            problems.append(Problem(locate(tree, p), dotted(p), "unknown computer; known: "
                                    + ", ".join(known), m.computer, True))
    return problems


@dataclass
class Draft:
    """A manifest read and checked as far as it can be without the modules' code."""

    tree: LocDict
    manifest: Manifest | None
    placed: Placed
    problems: list[Problem]

    def requests(self) -> list[dict[str, Any]]:
        """The checks left, one per module: entry point, parameters and topic names."""
        return [module_request(m.name, m.entry, m.params, list(m.timeouts), dict(m.remap))
                for m, _path in self.placed]

    def add_findings(self, found: list[list[Finding]]) -> None:
        """The results of `requests()`, in the same order."""
        for (_m, path), fs in zip(self.placed, found, strict=True):
            for f in fs:
                if path[0] != "modules" and f.rel[:1] == ("entry",):
                    f = replace(f, rel=f.rel[1:])  # a recorder's entry is the recorder itself
                self.problems.append(located(self.tree, path, f))

    def result(self) -> Manifest:
        if self.problems or self.manifest is None:
            raise ManifestError(self.problems)
        return self.manifest


def read_manifest(path: str | Path) -> Draft:
    """YAML, includes, schema, names and computers; ManifestError if the YAML is unreadable."""
    problems: list[Problem] = []
    tree: LocDict = load_tree(Path(path), problems)
    if problems and not tree:
        raise ManifestError(problems)
    apply_defaults(tree)
    man, placed, found = validate_parts(tree)
    problems += found
    problems += check_structure(placed, tree)
    return Draft(tree, man, placed, problems)


def load_manifest(path: str | Path, *, entries: bool = True) -> Manifest:
    """The validated manifest at `path`; ManifestError lists every problem found.

    Without `entries`, entry points are not imported (nor their parameters checked).
    """
    draft = read_manifest(path)
    draft.add_findings([check_request(r, entries) for r in draft.requests()])
    return draft.result()
