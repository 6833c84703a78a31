"""Printing user errors without tracebacks (docs/conventions.md "Command line")."""

from __future__ import annotations

import sys

from dexlaunch.manifest.yamlloc import ManifestError


def report_manifest_error(exc: ManifestError, path: str, tail: str = "nothing started") -> int:
    probs = sorted(exc.problems, key=lambda p: (p.loc.file, p.loc.line) if p.loc else ("", 0))
    for p in probs:
        print(f"error: {p}", file=sys.stderr)
    missing = list(dict.fromkeys(str(p.value) for p in probs
                                 if p.message.startswith("missing entry point")))
    if missing:
        print(f"{len(missing)} entry point{'s' if len(missing) != 1 else ''} missing (not "
              f"written yet, or not importable): {', '.join(missing)}",
              file=sys.stderr)
    plural = "s" if len(probs) != 1 else ""
    print(f"{path}: {len(probs)} problem{plural}; {tail}",
          file=sys.stderr)
    return 2
