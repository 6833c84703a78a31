"""Reading i,j / x,y point-pair files for camera calibration (thesis Appendix B).

CSV, one pair a line: `i, j, x, y` (pixel column, pixel row, metres right, metres ahead).
An optional header line, blank lines, `#` comments and a UTF-8 byte-order mark are skipped.
Ground points must be within `MAX_GROUND_M` and, given the image size, pixels within one image
side beyond each edge: values beyond are typos, and near the float limit they make the
homography NaN.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

MAX_GROUND_M = 1000.0  # |x|, |y|; no camera marks a taped-out point a kilometre away


class PairsError(ValueError):
    """A point-pair file that cannot be used; names the file, line and value."""


def parse_point_pairs(
    text: str, name: str = "<string>", size: tuple[int, int] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """`(ij, xy)` arrays `(n, 2)` from point-pair CSV text; pixels checked against `size` (W, H)."""
    ij, xy = [], []
    text = text.removeprefix("\ufeff")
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
        if max(abs(values[2]), abs(values[3])) > MAX_GROUND_M:
            raise PairsError(f"{name}:{lineno}: ground point ({values[2]:g}, {values[3]:g}) m is beyond "
                             f"{MAX_GROUND_M:g} m")
        # A point just off the image still fits (a synthetic set, a cropped frame); one a whole
        # image side away cannot have been marked on it.
        if size is not None and not all(-side <= v <= 2 * side for v, side in zip(values[:2], size, strict=True)):
            raise PairsError(f"{name}:{lineno}: pixel ({values[0]:g}, {values[1]:g}) is more than an image side "
                             f"outside the {size[0]}x{size[1]} image")
        ij.append(values[:2])
        xy.append(values[2:])
    if len(ij) < 4:
        raise PairsError(f"{name}: need at least 4 point pairs, found {len(ij)}")
    return np.array(ij), np.array(xy)


def read_point_pairs(path: str | Path, size: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise PairsError(f"{path}: cannot read: {exc.strerror}") from exc
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        lineno = data.count(b"\n", 0, exc.start) + 1
        raise PairsError(f"{path}:{lineno}: not UTF-8 text") from None
    return parse_point_pairs(text, str(path), size)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
