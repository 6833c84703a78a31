"""Broken copies of the real files give RndfError/MdfError naming file, line, text and reason."""

from __future__ import annotations

from pathlib import Path

import pytest

from modules.roadnet import MdfError, RndfError, check_mdf_against, load_mdf, load_rndf
from tests.conftest import DATA

SAMPLE = DATA / "rndf" / "darpa_sample_rndf_rev1.5.rndf"
SWRI = DATA / "rndf" / "swri_site_visit.rndf"


def _edit(src: Path, tmp_path: Path, old: str, new: str, count: int = 1) -> Path:
    text = src.read_bytes().decode()
    assert text.count(old) >= count, f"{old!r} not in {src.name}"
    out = tmp_path / src.name
    out.write_bytes(text.replace(old, new, count).encode())
    return out


def _line_of(path: Path, needle: str) -> int:
    for i, line in enumerate(path.read_bytes().decode().splitlines(), start=1):
        if needle in line:
            return i
    raise AssertionError(f"{needle!r} not in {path}")


def _errors(path: Path) -> RndfError:
    with pytest.raises(RndfError) as info:
        load_rndf(path)
    err = info.value
    assert err.path == str(path)
    return err


def test_bad_waypoint_count(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "lane  2.1\nnum_waypoints 5", "lane  2.1\nnum_waypoints 6")
    err = _errors(path)
    assert len(err.errors) == 1
    assert (err.line, err.text) == (_line_of(path, "lane  2.1") + 1, "num_waypoints 6")
    assert "says 6 but 5 found" in err.reason


def test_bad_segment_count_on_a_crlf_file(tmp_path: Path) -> None:
    path = _edit(SWRI, tmp_path, "num_segments\t3", "num_segments\t4")
    err = _errors(path)
    assert err.line == 6 and "num_segments says 4 but 3 found" in str(err)
    assert str(path) in str(err)


def test_dangling_exit(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "exit  5.1.2 2.1.1", "exit  5.1.2 2.1.9")
    err = _errors(path)
    assert err.line == _line_of(path, "exit  5.1.2 2.1.9")
    assert "2.1.9" in err.reason and "does not exist" in err.reason


def test_garbage_line(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "3.1.5 38.871750 -77.201662", "3.1.5 38.871750 -77.201662\nhello world")
    err = _errors(path)
    assert (err.line, err.text) == (_line_of(path, "hello world"), "hello world")
    assert "unexpected line in lane 3.1" in err.reason


def test_bad_number(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "1.2.3 38.875528 -77.202959", "1.2.3 38.87x528 -77.202959")
    err = _errors(path)
    assert len(err.errors) == 1  # no knock-on count or order error
    assert err.line == _line_of(path, "38.87x528") and "latitude" in err.reason
    assert err.text == "1.2.3 38.87x528 -77.202959"


def test_duplicate_waypoint_and_lane_ids(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "lane  8.2\n", "lane  8.1\n")
    text = path.read_text().replace("8.2.1 38.866370", "8.1.1 38.866370")
    path.write_text(text)
    err = _errors(path)
    reasons = [e.reason for e in err.errors]
    assert any("duplicate lane id 8.1" in r for r in reasons)
    assert any("duplicate waypoint id 8.1.1" in r for r in reasons)
    lanes = [i for i, s in enumerate(path.read_text().splitlines(), 1) if s == "lane  8.1"]
    dup = next(e for e in err.errors if "duplicate lane id" in e.reason)
    assert dup.line == lanes[1] and dup.text == "lane 8.1"


def test_duplicate_segment_id(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "segment 9\n", "segment 8\n")
    err = _errors(path)
    dup = next(e for e in err.errors if "duplicate segment/zone id 8" in e.reason)
    lines = [i for i, s in enumerate(path.read_text().splitlines(), 1) if s == "segment 8"]
    assert dup.line == lines[1]


def test_every_error_is_collected(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "num_lanes 2\nsegment_name  Michigan_Ave", "num_lanes 3\nsegment_name  Michigan_Ave")
    text = path.read_text().replace("stop  2.1.5", "stop  2.1.55").replace("checkpoint  3.1.6 4", "checkpoint  3.1.6 1")
    path.write_text(text)
    err = _errors(path)
    assert len(err.errors) == 3
    assert [e.line for e in err.errors] == sorted(e.line for e in err.errors)
    joined = err.report()
    assert "num_lanes says 3 but 2 found" in joined
    assert "stop refers to waypoint 2.1.55" in joined
    assert "duplicate checkpoint number 1" in joined
    assert all(line.startswith(f"{path}:") for line in joined.splitlines())


def test_missing_end_lane_resynchronises(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "5.1.2 38.869153 -77.205225\nend_lane\n", "5.1.2 38.869153 -77.205225\n")
    err = _errors(path)
    assert len(err.errors) == 1
    assert "lane 5.1 is not closed by end_lane" in err.reason
    assert err.line == _line_of(path, "5.1.2 38.869153") + 1  # the end_segment that came early


def test_waypoint_out_of_order(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "4.1.2 38.875027", "4.1.9 38.875027")
    err = _errors(path)
    assert err.line == _line_of(path, "4.1.9 38.875027") and "expected 4.1.2" in err.reason


def test_unclosed_comment(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "segment_name  Nevada_St", "segment_name  Nevada_St /* oops")
    err = _errors(path)
    assert len(err.errors) == 1  # the comment ends with its line: no cascade
    assert err.line == _line_of(path, "/* oops") and "not closed" in err.reason


def test_bad_lane_id_skips_the_lane_block(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "lane  6.1\n", "lane  6.x\n")
    err = _errors(path)
    bad = [e for e in err.errors if "'6.x' is not an id" in e.reason]
    assert [e.line for e in bad] == [_line_of(path, "lane  6.x")]
    # The lane's body is skipped, not reported line by line; only its absence shows later.
    assert not any("unexpected line" in e.reason for e in err.errors)
    assert any("num_lanes says 2 but 1 found" in e.reason for e in err.errors)


def test_mdf_count_and_unknown_checkpoint(tmp_path: Path) -> None:
    bad = _edit(DATA / "rndf" / "swri_site_visit.mdf", tmp_path, "num_checkpoints\t4", "num_checkpoints\t5")
    with pytest.raises(MdfError) as info:
        load_mdf(bad)
    assert info.value.line == 6 and "says 5 but 4 found" in info.value.reason
    unknown = _edit(DATA / "rndf" / "swri_site_visit.mdf", tmp_path, "\n7\n", "\n77\n")
    with pytest.raises(MdfError) as info:
        check_mdf_against(load_mdf(unknown), load_rndf(SWRI))
    assert info.value.line == 7 and "checkpoint 77" in info.value.reason


def test_accepted_oddities_are_warnings_with_their_lines(tmp_path: Path) -> None:
    path = _edit(SAMPLE, tmp_path, "exit  5.1.2 2.1.1\n", "exit  5.1.2 2.1.1\nexit  5.1.2 2.1.1\n")
    text = path.read_text().replace("2.1.5 38.875293 -77.205711\n", "2.1.5 38.875293 -77.205711\nlane_width  12\n")
    text = text.replace("stop  8.1.2\n", "stop  8.1.2\nstop  8.2.2\n", 1)
    path.write_text(text)
    rndf = load_rndf(path)  # no error
    got = sorted((w.line, w.reason) for w in rndf.warnings)
    expected_lines = sorted([
        _line_of(path, "2.1.5 38.875293") + 1,  # the lane_width after the waypoints
        _line_of(path, "exit  5.1.2 2.1.1") + 1,  # the repeated exit
        _line_of(path, "stop  8.1.2") + 1,  # lane 8.1 lists a stop of lane 8.2
    ])
    assert [line for line, _ in got] == expected_lines
    reasons = " | ".join(r for _, r in got)
    assert "lane_width after the waypoints" in reasons
    assert "the same exit is already on line" in reasons
    assert "stop of waypoint 8.2.2 is listed under lane 8.1" in reasons
