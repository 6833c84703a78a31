"""The timestamp sidecar of a recording, so a recorded drive replays with its real timing.

Format (CSV, UTF-8): a header line `sequence,stamp_ns`, then one row per frame in frame order:
the device's sequence number (gaps are frames the device dropped) and the capture time in
integer nanoseconds. Sequence and stamp must both increase. Lines starting with `#` and blank
lines are ignored.

    sequence,stamp_ns
    0,1700000000000000000
    1,1700000000066666667

Where it lives: `drive.avi` -> `drive.avi.timestamps.csv`; an image folder `DIR/*.png` ->
`DIR/timestamps.csv` (rows in the sorted order of the file names).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from hal.camera.errors import CameraError

HEADER = "sequence,stamp_ns"
INT64_MAX = 2**63 - 1  # stamps are int64 ns on the bus (topics/messages/base.py)


class TimestampFileError(CameraError, ValueError):
    """A sidecar that cannot be read; names the file, line and value."""


@dataclass(frozen=True)
class StampRow:
    sequence: int
    stamp_ns: int


def sidecar_for_video(path: Path) -> Path:
    return path.with_name(path.name + ".timestamps.csv")


def sidecar_for_images(directory: Path) -> Path:
    return directory / "timestamps.csv"


def _cell(raw: str) -> int:
    """Plain ASCII digits, with a minus sign only so a negative value gets its own error;
    int() would also take "1_000", "+1" and non-ASCII digits."""
    if not re.fullmatch(r"-?[0-9]+", raw):
        raise ValueError(raw)
    return int(raw)


def parse_timestamps(text: str, name: str = "<timestamps>") -> list[StampRow]:
    """Rows of a sidecar; TimestampFileError names `name`, the line and the bad value."""
    rows: list[StampRow] = []
    header_seen = False
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if not header_seen:
            if line.replace(" ", "") != HEADER:
                raise TimestampFileError(f"{name}:{lineno}: header {line!r} is not {HEADER!r}")
            header_seen = True
            continue
        cells = [c.strip() for c in line.split(",")]
        if len(cells) != 2:
            raise TimestampFileError(f"{name}:{lineno}: {line!r} has {len(cells)} fields, expected 2")
        try:
            seq, stamp = _cell(cells[0]), _cell(cells[1])
        except ValueError:
            raise TimestampFileError(f"{name}:{lineno}: {line!r} is not two integers") from None
        if seq < 0 or stamp < 0:
            raise TimestampFileError(f"{name}:{lineno}: negative value in {line!r}")
        if seq > INT64_MAX or stamp > INT64_MAX:
            raise TimestampFileError(f"{name}:{lineno}: {line!r}: beyond a 64-bit integer "
                                     f"(at most {INT64_MAX})")
        if rows and (seq <= rows[-1].sequence or stamp <= rows[-1].stamp_ns):
            raise TimestampFileError(f"{name}:{lineno}: {line!r} does not increase after the row before")
        rows.append(StampRow(seq, stamp))
    if not header_seen:
        raise TimestampFileError(f"{name}:1: empty file, expected the header {HEADER!r}")
    if not rows:
        raise TimestampFileError(f"{name}: no rows after the header")
    return rows


def read_timestamps(path: Path) -> list[StampRow] | None:
    """The rows of the sidecar at `path`, or None if there is none."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise TimestampFileError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise TimestampFileError(f"{path}:{line}: not UTF-8 text (byte "
                                 f"{raw[exc.start:exc.start + 1]!r})") from None
    return parse_timestamps(text, str(path))


def format_timestamps(rows: list[StampRow]) -> str:
    return HEADER + "\n" + "".join(f"{r.sequence},{r.stamp_ns}\n" for r in rows)
