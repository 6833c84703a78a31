"""Checks shared by the commands: output paths and image writing.

A command checks its outputs before the work starts (a run of minutes must not end in
"cannot write"), and writes images through `write_image`, which fails clearly where
`cv2.imwrite` would raise or quietly return False. Stdlib only at the top (see
`dexlaunch/commands/__init__.py`); cv2 is imported where an image is involved.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any


class OutputError(ValueError):
    """An output that cannot be written; the message names the option and the path."""


def check_suffix(path: Path, option: str, suffixes: tuple[str, ...]) -> None:
    if path.suffix.lower() not in suffixes:
        raise OutputError(f"{option} {path}: must end in {' or '.join(suffixes)}")


def check_image_suffix(path: Path, option: str) -> None:
    """An image name OpenCV can encode (.png, .jpg, ...)."""
    import cv2

    if not cv2.haveImageWriter(str(path)):
        raise OutputError(f"{option} {path}: OpenCV cannot write a {path.suffix or 'suffix-less'} image; "
                          "use .png or .jpg")


def check_output_file(path: Path, option: str) -> None:
    """Raise OutputError unless a file can be written at `path`.

    Probed by opening it (created and removed again if it did not exist), not by permission
    bits: those say yes for root in /proc and in read-only mounts.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{option} {path}: is a folder, not a file")
    parent = path.parent
    if not parent.is_dir():
        raise OutputError(f"{option} {path}: the folder {parent} does not exist")
    existed = path.exists()
    try:
        with open(path, "ab" if existed else "xb"):
            pass
    except OSError as exc:
        raise OutputError(f"{option} {path}: cannot write here: {exc.strerror or exc}") from None
    if not existed:
        try:
            path.unlink()
        except OSError:
            pass


def check_output_image(path: Path, option: str) -> None:
    check_image_suffix(path, option)
    check_output_file(path, option)


def prepare_output_dir(path: Path, option: str) -> None:
    """Create the folder `path` (and its parents) and check a file can be written in it."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{option} {path}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=path, prefix=".write_probe_")
    except OSError as exc:
        raise OutputError(f"{option} {path}: cannot write a folder here: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(probe)


def write_image(path: Path, image: Any, option: str) -> None:
    """`cv2.imwrite`, with OpenCV's exception and its False result both made an OutputError."""
    import cv2

    try:
        ok = cv2.imwrite(str(path), image)
    except cv2.error as exc:
        raise OutputError(f"{option} {path}: cannot write the image: {str(exc).strip()}") from None
    if not ok:
        raise OutputError(f"{option} {path}: cannot write the image (is the folder writable?)")
