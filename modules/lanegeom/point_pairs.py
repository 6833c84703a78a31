"""Reading i,j / x,y point-pair files for camera calibration (thesis Appendix B).

CSV, one pair a line: `i, j, x, y` (pixel column, pixel row, metres right, metres ahead).
An optional header line, blank lines and `#` comments are skipped.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


class PairsError(ValueError):
    """A point-pair file that cannot be used; names the file, line and value."""


def parse_point_pairs(text: str, name: str = "<string>") -> tuple[np.ndarray, np.ndarray]:
    """`(ij, xy)` arrays `(n, 2)` from point-pair CSV text."""
    ij, xy = [], []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        cells = [c.strip() for c in line.split(",")]
        if len(cells) != 4:
            raise PairsError(f"{name}:{lineno}: expected 4 values i,j,x,y, got {len(cells)}: {raw.strip()!r}")
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if not ij and all(c.replace("_", "").isalpha() for c in cells):
                continue  # a header line
            bad = next(c for c in cells if not _is_float(c))
            raise PairsError(f"{name}:{lineno}: not a number: {bad!r}") from None
        if not all(np.isfinite(values)):
            raise PairsError(f"{name}:{lineno}: values must be finite, got {raw.strip()!r}")
        ij.append(values[:2])
        xy.append(values[2:])
    if len(ij) < 4:
        raise PairsError(f"{name}: need at least 4 point pairs, found {len(ij)}")
    return np.array(ij), np.array(xy)


def read_point_pairs(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise PairsError(f"{path}: cannot read: {exc.strerror}") from exc
    return parse_point_pairs(text, str(path))


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
