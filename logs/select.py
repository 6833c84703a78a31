"""Which topics a recorder or a player keeps: include and exclude globs over key expressions.

Globs follow Zenoh key expressions: `*` is one chunk between slashes, `**` any number of chunks
(`dex/camera/*/frame`, `dex/detect/**`). A plain `*` inside a chunk (`dex/detect/rake*/lines`)
matches within that chunk, as in a shell.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Iterable
from functools import lru_cache

from topics import registry


def _chunks_match(pat: list[str], key: list[str]) -> bool:
    if not pat:
        return not key
    head = pat[0]
    if head == "**":
        return any(_chunks_match(pat[1:], key[i:]) for i in range(len(key) + 1))
    if not key:
        return False
    return fnmatch.fnmatchcase(key[0], head) and _chunks_match(pat[1:], key[1:])


def glob_match(pattern: str, key: str) -> bool:
    return _chunks_match(pattern.strip("/").split("/"), key.strip("/").split("/"))


def unlogged_topics() -> list[str]:
    """Registry topics that are not recorded by default (the clock, control topics)."""
    return [t.key for t in registry.TOPICS if not t.logged]


class TopicFilter:
    """Keeps a key when it matches an include glob (all keys if none) and no exclude glob."""

    def __init__(self, include: Iterable[str] = (), exclude: Iterable[str] = ()) -> None:
        self.include = tuple(include)
        self.exclude = tuple(exclude)
        self._keep = lru_cache(maxsize=4096)(self._decide)

    def _decide(self, key: str) -> bool:
        if self.include and not any(glob_match(p, key) for p in self.include):
            return False
        return not any(glob_match(p, key) for p in self.exclude)

    def __call__(self, key: str) -> bool:
        return self._keep(key)
