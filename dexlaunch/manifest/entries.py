"""The checks of one module that need its code: entry point, parameters, topic names (thesis 5.1).

They import the module's entry point (cv2 and all) and the topic registry (the message models,
numpy). `dexlaunch check` runs them in its own process; `dexlaunch up` has its zygote run them,
because the zygote imports all of that anyway to fork the modules, so the launcher never does.
A finding names its setting by its path below the module's entry of the manifest; the caller,
which holds the YAML tree, turns that into file:line.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError


@dataclass(frozen=True)
class Finding:
    rel: tuple[Any, ...]  # path below the module's entry, e.g. ("params", "rate_hz")
    message: str
    value: Any = None
    has_value: bool = False

    def to_json(self) -> dict[str, Any]:
        return {"rel": list(self.rel), "message": self.message, "value": self.value,
                "has_value": self.has_value}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Finding:
        return cls(tuple(d["rel"]), d["message"], d.get("value"), bool(d.get("has_value")))


def error_findings(exc: ValidationError, prefix: tuple[Any, ...] = ()) -> list[Finding]:
    """Pydantic's errors in our words (an unknown key is an "unknown setting")."""
    out = []
    for err in exc.errors():
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = "unknown setting"
        loc = err["loc"][:-1] if err["loc"][-1:] == ("[key]",) else err["loc"]  # a dict's key
        out.append(Finding((*prefix, *loc), msg, err.get("input"),
                           err["type"] != "missing"))
    return out


def entry_findings(name: str, entry: str, params: dict[str, Any], preflight: bool = False) -> list[Finding]:
    """Import `entry` and validate `params` against its class's own `Params` model; with
    `preflight` (the module is about to start on this computer) also run its `preflight`."""
    from topics.runtime import EntryError, Module, load_entry

    # Modules run as `python -m topics.runtime` from this directory, which puts it on their path.
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    try:
        cls = load_entry(entry)
    except EntryError as exc:
        return [Finding(("entry",), f"missing entry point of module {name!r}: {exc}", entry, True)]
    if not (isinstance(cls, type) and issubclass(cls, Module)):
        return [Finding(("entry",), "not a topics.runtime.Module subclass", entry, True)]
    try:
        model = cls.Params.model_validate(params)
    except ValidationError as exc:
        return error_findings(exc, ("params",))
    if not preflight:
        return []
    return [Finding(("params", key), problem, params.get(key), key in params)
            for key, problem in cls.preflight(model)]


def _not_concrete(key: str) -> bool:
    """True if `key` is no single Zenoh key: a wildcard (`*`, `**`), `?`, `#`, `$` or an empty
    chunk (what `up` would fail on, or publish on as a wildcard)."""
    return any(c in key for c in "*?#$") or "" in key.split("/")


def topic_findings(name: str, timeouts: list[str], remap: dict[str, str]) -> list[Finding]:
    """Topics in `timeouts` and `remap` that are not in topics/registry.py, and remap targets
    that are not concrete keys or carry another message model than their source."""
    from topics import registry

    def spec(key: str) -> registry.TopicSpec | None:
        try:
            return registry.lookup(key)
        except registry.UnknownTopic:
            return None

    out = [Finding((what, key), "unknown topic (not in topics/registry.py)", key, True)
           for what, keys in (("timeouts", timeouts), ("remap", remap)) for key in keys
           if spec(key) is None]
    for src, dst in remap.items():
        head = f"module {name!r}: remap {src!r} -> {dst!r}: target"
        if _not_concrete(dst):
            out.append(Finding(("remap", src), f"{head} is not a concrete key (no '*', '**', "
                               "'?', '#', '$' or empty chunk)", dst, True))
        elif (a := spec(src)) and (b := spec(dst)) and a.model is not b.model:
            out.append(Finding(("remap", src), f"{head} carries {b.model.__name__}, not "
                               f"{a.model.__name__}", dst, True))
    return out


def module_request(name: str, entry: str, params: dict[str, Any], timeouts: list[str],
                   remap: dict[str, str]) -> dict[str, Any]:
    """What `check_request` needs of one module, as JSON (it crosses to the zygote). A caller
    that is about to start the module here sets "preflight": True in it."""
    return {"name": name, "entry": entry, "params": params, "timeouts": timeouts, "remap": remap}


def check_request(req: dict[str, Any], entries: bool = True) -> list[Finding]:
    found = topic_findings(req["name"], req["timeouts"], req["remap"])
    if entries:
        found += entry_findings(req["name"], req["entry"], req["params"], bool(req.get("preflight")))
    return found
