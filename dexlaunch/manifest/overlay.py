"""`include:` and overlays: sim.yaml and dexter.yaml share one module list (thesis 5.1).

A manifest may say `include: [base.yaml, ...]` (paths relative to itself). The included
documents are merged in order, then the including document over them:
- mappings merge key by key, recursively; scalars and plain lists are replaced;
- `computers` and `modules` merge by `name`, `recorders` by `computer`: an entry with a known
  name changes only the fields it gives (e.g. just the `entry` and `params` of a HAL backend);
  `remove: true` drops it;
- `defaults` are then merged under every module (a module's own values win).
Every value keeps the file and line it came from.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dexlaunch.manifest.yamlloc import LocDict, LocList, Problem, load_located

KEYED = {"computers": "name", "modules": "name", "recorders": "computer"}
MODULE_DEFAULTS = ("restart", "watchdog_s", "startup_s", "env")
MAX_DEPTH = 8


def merge(base: Any, over: Any) -> Any:
    if isinstance(base, LocDict) and isinstance(over, LocDict):
        out = LocDict(over.loc)
        for src in (base, over):
            for k, v in src.items():
                out[k] = merge(out[k], v) if src is over and k in out else v
                out.locs[k] = src.locs[k]
        return out
    return over


def merge_keyed(base: LocList, over: LocList, key: str, problems: list[Problem]) -> LocList:
    out = LocList(over.loc)
    index: dict[Any, int] = {}
    for item, loc in zip(base, base.locs, strict=True):
        if isinstance(item, LocDict) and isinstance(item.get(key), str):
            index[item[key]] = len(out)
        out.append(item)
        out.locs.append(loc)
    removed: set[int] = set()
    for item, loc in zip(over, over.locs, strict=True):
        name = item.get(key) if isinstance(item, LocDict) else None
        if isinstance(name, str) and name in index and index[name] not in removed:
            i = index[name]
            if item.get("remove") is True:
                removed.add(i)
                continue
            out[i] = merge(out[i], item)
            out.locs[i] = loc
        elif isinstance(item, LocDict) and item.get("remove") is True:
            problems.append(Problem(loc, f"{key} {name!r}", "remove: nothing of that name to "
                                    "remove", name, True))
        else:
            out.append(item)
            out.locs.append(loc)
    kept = LocList(out.loc)
    for i, (item, loc) in enumerate(zip(out, out.locs, strict=True)):
        if i not in removed:
            kept.append(item)
            kept.locs.append(loc)
    return kept


def overlay(base: LocDict, over: LocDict, problems: list[Problem]) -> LocDict:
    out = LocDict(over.loc)
    for k in set(base) | set(over):
        if k in base and k in over and k in KEYED and isinstance(base[k], LocList) \
                and isinstance(over[k], LocList):
            out[k] = merge_keyed(base[k], over[k], KEYED[k], problems)
        elif k in over:
            out[k] = merge(base[k], over[k]) if k in base else over[k]
        else:
            out[k] = base[k]
        out.locs[k] = (over if k in over else base).locs[k]
    return out


def load_tree(path: Path, problems: list[Problem], depth: int = 0,
              chain: tuple[Path, ...] = ()) -> LocDict:
    """The merged document of `path` and everything it includes."""
    doc, found = load_located(path)
    problems.extend(found)
    if doc is None:
        return LocDict(found[0].loc if found else None)
    if not isinstance(doc, LocDict):
        problems.append(Problem(getattr(doc, "loc", None), "", "a manifest is a mapping "
                                "(session:, computers:, modules:, ...)"))
        return LocDict(getattr(doc, "loc", None))
    check_removes(doc, problems)
    includes = doc.pop("include", None)
    inc_loc = doc.locs.pop("include", doc.loc)
    if includes is None:
        return finish(doc, problems) if depth == 0 else doc
    if isinstance(includes, str):
        one = includes
        includes = LocList(inc_loc)
        includes.append(one)
        includes.locs.append(inc_loc)
    if not isinstance(includes, list):
        problems.append(Problem(inc_loc, "include", "must be a file name or a list of them",
                                includes, True))
        return doc
    merged = LocDict(doc.loc)
    for i, name in enumerate(includes):
        loc = includes.locs[i] if isinstance(includes, LocList) else inc_loc
        if not isinstance(name, str):
            problems.append(Problem(loc, "include", "must be a file name", name, True))
            continue
        if not name.strip():
            problems.append(Problem(loc, "include", "empty file name", name, True))
            continue
        target = (path.parent / name).resolve()
        if target in chain or target == path.resolve() or depth >= MAX_DEPTH:
            problems.append(Problem(loc, "include", "include cycle or too deep", name, True))
            continue
        if target.is_dir():
            problems.append(Problem(loc, "include", "is a folder, not a file", str(target),
                                    True))
            continue
        if not target.is_file():
            problems.append(Problem(loc, "include", "no such file", str(target), True))
            continue
        sub = load_tree(target, problems, depth + 1, (*chain, path.resolve()))
        merged = overlay(merged, sub, problems)
    out = overlay(merged, doc, problems)
    return finish(out, problems) if depth == 0 else out


def check_removes(doc: LocDict, problems: list[Problem]) -> None:
    """`remove:` must be `true` and go with the name of the entry it drops.

    A bad one is reported here and left out, so it is not also an "unknown setting".
    """
    for part, key in KEYED.items():
        items = doc.get(part)
        if not isinstance(items, LocList):
            continue
        keep = LocList(items.loc)
        for i, (item, loc) in enumerate(zip(items, items.locs, strict=True)):
            if isinstance(item, LocDict) and "remove" in item:
                value = item["remove"]
                if value is not True:
                    problems.append(Problem(item.locs["remove"], f"{part}[{i}].remove",
                                            "remove must be true (it drops the entry of that "
                                            f"{key}); leave it out to keep the entry", value,
                                            True))
                    del item["remove"]
                    del item.locs["remove"]
                elif not isinstance(item.get(key), str):
                    problems.append(Problem(loc, f"{part}[{i}]", f"remove: true needs the {key} "
                                            "of the entry to remove", item.get(key),
                                            key in item))
                    continue
            keep.append(item)
            keep.locs.append(loc)
        doc[part] = keep


def finish(doc: LocDict, problems: list[Problem]) -> LocDict:
    """The whole manifest: a `remove: true` still there had nothing to remove."""
    for part, key in KEYED.items():
        items = doc.get(part)
        if not isinstance(items, LocList):
            continue
        keep = LocList(items.loc)
        for item, loc in zip(items, items.locs, strict=True):
            if isinstance(item, LocDict) and item.get("remove") is True:
                problems.append(Problem(loc, f"{key} {item.get(key)!r}", "remove: nothing of "
                                        "that name to remove", item.get(key), True))
                continue
            keep.append(item)
            keep.locs.append(loc)
        doc[part] = keep
    return doc


def apply_defaults(doc: LocDict) -> None:
    """Merge `defaults` under each module, so partial overrides keep the other defaults."""
    defaults = doc.get("defaults")
    modules = doc.get("modules")
    if not isinstance(defaults, LocDict) or not isinstance(modules, LocList):
        return
    for i, mod in enumerate(modules):
        if not isinstance(mod, LocDict):
            continue
        base = LocDict(mod.loc)
        for k in MODULE_DEFAULTS:
            if k in defaults:
                base[k] = defaults[k]
                base.locs[k] = defaults.locs[k]
        modules[i] = merge(base, mod)
