"""The timestamp sidecar format (hal.camera.files.timestamps)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hal.camera.files.timestamps import (
    StampRow,
    TimestampFileError,
    format_timestamps,
    parse_timestamps,
    read_timestamps,
    sidecar_for_images,
    sidecar_for_video,
)


def test_round_trip_and_comments(tmp_path: Path) -> None:
    rows = [StampRow(0, 100), StampRow(2, 250)]
    text = "# recorded on dexter\n" + format_timestamps(rows) + "\n"
    path = tmp_path / "a.csv"
    path.write_text(text)
    assert read_timestamps(path) == rows
    assert read_timestamps(tmp_path / "missing.csv") is None


def test_sidecar_names() -> None:
    assert sidecar_for_video(Path("/x/drive.avi")) == Path("/x/drive.avi.timestamps.csv")
    assert sidecar_for_images(Path("/x/frames")) == Path("/x/frames/timestamps.csv")


@pytest.mark.parametrize(
    ("text", "where", "what"),
    [
        ("", "f.csv:1", "empty"),
        ("seq,stamp\n0,1\n", "f.csv:1", "header"),
        ("sequence,stamp_ns\n0,1\n1,x\n", "f.csv:3", "'1,x'"),
        ("sequence,stamp_ns\n0,1,2\n", "f.csv:2", "3 fields"),
        ("sequence,stamp_ns\n0,10\n1,10\n", "f.csv:3", "does not increase"),
        ("sequence,stamp_ns\n0,-10\n", "f.csv:2", "negative"),
        ("sequence,stamp_ns\n", "f.csv", "no rows"),
    ],
)
def test_errors_name_file_line_and_value(text: str, where: str, what: str) -> None:
    with pytest.raises(TimestampFileError) as err:
        parse_timestamps(text, "f.csv")
    assert str(err.value).startswith(where) and what in str(err.value)
