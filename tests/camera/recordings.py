"""Small real recordings for the tests: MJPG .avi files and PNG folders, with sidecars."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from hal.camera.files.timestamps import StampRow, format_timestamps


def frame_with_value(i: int, w: int = 64, h: int = 48) -> np.ndarray:
    """A flat BGR frame whose brightness identifies it (i < 31) after lossy coding."""
    return np.full((h, w, 3), 4 + 8 * (i % 31), np.uint8)


def value_of(img: np.ndarray) -> int:
    return round((float(img.mean()) - 4) / 8)


def write_avi(path: Path, n: int, fps: float = 15.0, w: int = 64, h: int = 48,
              rows: list[StampRow] | None = None) -> Path:
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    assert out.isOpened(), "OpenCV cannot write MJPG .avi here"
    for i in range(n):
        out.write(frame_with_value(i, w, h) if w == 64 else np.full((h, w, 3), i % 256, np.uint8))
    out.release()
    if rows is not None:
        Path(str(path) + ".timestamps.csv").write_text(format_timestamps(rows))
    return path


def write_pngs(folder: Path, n: int, rows: list[StampRow] | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        cv2.imwrite(str(folder / f"frame_{i:04d}.png"), frame_with_value(i))
    if rows is not None:
        (folder / "timestamps.csv").write_text(format_timestamps(rows))
    return folder
