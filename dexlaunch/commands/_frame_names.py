"""Frame names of `dexlaunch detect`: safe as one file name, and unique within a run."""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from typing import Any

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]")


def safe_name(name: str) -> str:
    """`name` as one file name inside the overlay folder. A log's camera id is whatever the
    recorder got ("../../x", "a/b"), so anything outside [A-Za-z0-9._-] becomes "_", and a
    leading "_" keeps the name from being empty, hidden, "." or ".."."""
    safe = _UNSAFE.sub("_", name)
    return safe if safe and not safe.startswith(".") else "_" + safe


def unique_names(frames: Iterable[tuple[str, int, Any]]) -> Iterator[tuple[str, int, Any]]:
    """The frames under safe names, a repeated one suffixed -2, -3, ...: two log frames with one
    sequence number would otherwise share a JSON row name and overwrite each other's overlay."""
    seen: set[str] = set()
    last: dict[str, int] = {}  # name -> its last suffix, so a camera that never counts frames stays linear
    for name, stamp, data in frames:
        base = unique = safe_name(name)
        k = last.get(base, 1)
        while unique in seen:
            k += 1
            unique = f"{base}-{k}"
        last[base] = k
        seen.add(unique)
        yield unique, stamp, data
