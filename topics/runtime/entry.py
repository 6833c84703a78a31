"""Resolving `package.module:Class` entry points, with errors a person can act on."""

from __future__ import annotations

import importlib
from typing import Any


class EntryError(ValueError):
    pass


def load_entry(entry: str) -> Any:
    """The class named by `package.module:Class`; EntryError says what is missing."""
    mod_name, sep, attr = entry.partition(":")
    if not sep or not mod_name or not attr or not attr.isidentifier():
        raise EntryError(f"entry point {entry!r} is not of the form package.module:Class")
    try:
        mod = importlib.import_module(mod_name)
    except ModuleNotFoundError as exc:
        raise EntryError(f"entry point {entry!r}: module {exc.name!r} not found") from exc
    except Exception as exc:  # noqa: BLE001 - an import that crashes is the user's to see
        raise EntryError(f"entry point {entry!r}: importing {mod_name} failed: {exc!r}") from exc
    try:
        return getattr(mod, attr)
    except AttributeError:
        raise EntryError(f"entry point {entry!r}: {mod_name} has no {attr!r}") from None
