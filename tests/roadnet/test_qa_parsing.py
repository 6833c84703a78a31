"""QA's findings on the RNDF/MDF parsers and `dexlaunch rndf`: line numbers that agree with
`grep -n`, progress on long parses, far-apart waypoints, strict whole numbers, repeated header
keys and the exit code of a failed write. Small files built in tmp_path."""

from __future__ import annotations

import io
import re
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dexlaunch.commands import rndf as rndf_cmd
from modules.roadnet import (
    MdfError,
    RndfError,
    RoadGraph,
    centerline,
    load_mdf,
    load_rndf,
    parse_rndf,
)

MINI = """RNDF_name mini
num_segments 1
num_zones 0
segment 1
num_lanes 1
lane 1.1
num_waypoints 3
checkpoint 1.1.3 1
1.1.1 29.4460 -98.6070
1.1.2 29.4462 -98.6070
1.1.3 29.4464 -98.6071
end_lane
end_segment
end_file
"""

MDF = """MDF_name m
RNDF mini
format_version 1.0
creation_date 2007-01-01
checkpoints
num_checkpoints 1
1
end_checkpoints
speed_limits
num_speed_limits 1
1 5 25
end_speed_limits
end_file
"""


def _run(*args: str | Path, **kw) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "rndf", *map(str, args)],
                          capture_output=True, text=True, timeout=120, **kw)


def _errors(text: str) -> RndfError:
    with pytest.raises(RndfError) as info:
        parse_rndf(text, "t.rndf")
    return info.value


# -- 1. line numbers ---------------------------------------------------------------------------
def test_line_numbers_count_newlines_only(tmp_path: Path) -> None:
    # A form feed, NEL and LINE SEPARATOR inside a closed comment and alone on lines: they are
    # blanks, not line breaks, so the only error is the count, at the line grep -n gives.
    text = MINI.replace("num_zones 0\n", "num_zones 0\n\f\n\u2028\n/* page\fbreak \x85 x \u2028 y */\n")
    text = text.replace("num_waypoints 3", "num_waypoints 4").replace("\n", "\r\n")
    path = tmp_path / "ff.rndf"
    path.write_bytes(text.encode())
    grep = subprocess.run(["grep", "-n", "num_waypoints", str(path)], capture_output=True, text=True, timeout=10)
    grep_line = int(grep.stdout.split(":")[0])
    with pytest.raises(RndfError) as info:
        load_rndf(path)
    assert [(e.line, e.reason) for e in info.value.errors] == [(grep_line, "num_waypoints says 4 but 3 found")]
    assert grep_line == 10
    # An old-Mac file (CR only, no LF anywhere) still reads as lines.
    assert parse_rndf(MINI.replace("\n", "\r")).counts()["waypoints"] == 3


# -- 2. progress -------------------------------------------------------------------------------
def _big(lanes: int, points: int) -> str:
    out = [f"RNDF_name big\nnum_segments 1\nnum_zones 0\nsegment 1\nnum_lanes {lanes}\n"]
    for a in range(1, lanes + 1):
        out.append(f"lane 1.{a}\nnum_waypoints {points}\n")
        out.extend(f"1.{a}.{k}\t{29.4 + a * 1e-4:.7f}\t{-98.6 + k * 1e-4:.7f}\n" for k in range(1, points + 1))
        out.append("end_lane\n")
    return "".join(out) + "end_segment\nend_file\n"


def test_progress_on_stderr_for_a_long_parse(tmp_path: Path) -> None:
    path = tmp_path / "big.rndf"
    path.write_text(_big(40, 1000))  # 40 k waypoints, about 1.2 MB
    err = io.StringIO()
    rndf = rndf_cmd._load(path, progress=rndf_cmd.Progress(path, err, after=0.0, every=0.0))
    assert not isinstance(rndf, int) and rndf.counts()["waypoints"] == 40_000
    shown = [int(m) for m in re.findall(rf"^{re.escape(str(path))}: (\d+)% read", err.getvalue(), re.M)]
    assert len(shown) >= 3 and shown == sorted(shown) and shown[-1] == 100
    # A parse shorter than `after` says nothing (an hour: no machine is that slow).
    quiet = io.StringIO()
    rndf_cmd._load(path, progress=rndf_cmd.Progress(path, quiet, after=3600.0))
    assert quiet.getvalue() == ""


# -- 3. far-apart waypoints --------------------------------------------------------------------
def test_centreline_samples_are_capped() -> None:
    pts = np.array([[0.0, 0.0], [50_000.0, 0.0], [50_000.0, 100_000.0], [0.0, 100_000.0]])
    dense, knots = centerline.catmull_rom(pts)
    assert len(dense) <= centerline.MAX_LANE_POINTS + 9 * (len(pts) - 1) + 1
    np.testing.assert_allclose(dense[knots], pts, atol=1e-6)  # still through every waypoint
    near, _ = centerline.catmull_rom(pts / 1000.0)  # a normal lane keeps 4 points per metre
    assert len(near) >= 4 * 200


def _limit_memory() -> None:  # so the old code fails fast instead of eating the machine
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))


def test_draw_far_apart_waypoints(tmp_path: Path) -> None:
    # 150 km apart (1.35 degrees of latitude): drawn, with a capped number of samples.
    wide = tmp_path / "wide.rndf"
    wide.write_text(MINI.replace("1.1.3 29.4464 -98.6071", "1.1.3 30.7960 -98.6071"))
    graph = RoadGraph(load_rndf(wide))
    assert len(graph.lanes[(1, 1)].curve.points) <= centerline.MAX_LANE_POINTS + 19
    png = tmp_path / "wide.png"
    out = _run("draw", wide, "-o", png, "--width", "400", preexec_fn=_limit_memory)
    assert out.returncode == 0, out.stderr[-2000:]
    assert png.stat().st_size > 0
    # QA's far.rndf: across the globe, beyond what a plane map can hold: refused, with the line.
    far = tmp_path / "far.rndf"
    far.write_text(MINI.replace("1.1.2 29.4462 -98.6070", "1.1.2 -60.0 80.0")
                   .replace("1.1.3 29.4464 -98.6071", "1.1.3 60.0 -170.0"))
    out = _run("draw", far, "-o", tmp_path / "far.png", preexec_fn=_limit_memory)
    assert out.returncode == 2, out.stderr[-2000:]
    assert f"{far}:9: waypoint 1.1.1 is " in out.stderr and "within 200 km" in out.stderr
    assert "Traceback" not in out.stderr and not (tmp_path / "far.png").exists()


# -- 4. whole numbers --------------------------------------------------------------------------
@pytest.mark.parametrize(("old", "new", "line"), [
    ("segment 1\n", "segment 1_0\n", 4),
    ("num_waypoints 3", "num_waypoints +3", 7),
    ("num_lanes 1", "num_lanes \uff11", 5),
    ("checkpoint 1.1.3 1", "checkpoint 1.1.3 0x1", 8),
    ("1.1.1 29.4460", "1.1.\uff11 29.4460", 9),
    ("1.1.1 29.4460", "1.1.1 2_9.4460", 9),
])
def test_numbers_are_ascii_digits(old: str, new: str, line: int) -> None:
    err = _errors(MINI.replace(old, new, 1))
    value = next(t for t in new.split() if t not in old.split())
    at = [e for e in err.errors if e.line == line]
    assert len(at) == 1 and repr(value) in at[0].reason, err.report()
    # Nothing is read as the number int() would make of it (`1_0` as segment 10...); a skipped
    # segment block only leaves the segment count short.
    assert all(e.line in (line, 2) for e in err.errors), err.report()
    assert "inside segment" not in err.report()


def test_negative_whole_number_is_named() -> None:
    err = _errors(MINI.replace("num_waypoints 3", "num_waypoints -3"))
    assert err.line == 7 and err.reason == "num_waypoints must not be negative, not -3"


@pytest.mark.parametrize(("old", "new", "line"), [("\n1\nend_checkpoints", "\n1_0\nend_checkpoints", 7),
                                                  ("1 5 25", "1 5 2_5", 11),
                                                  ("num_checkpoints 1", "num_checkpoints +1", 6)])
def test_mdf_numbers_are_ascii_digits(tmp_path: Path, old: str, new: str, line: int) -> None:
    path = tmp_path / "m.mdf"
    path.write_text(MDF.replace(old, new))
    with pytest.raises(MdfError) as info:
        load_mdf(path)
    value = next(t for t in new.split() if t not in old.split())
    assert [e.line for e in info.value.errors] == [line], info.value.report()
    assert repr(value) in info.value.reason


# -- 5. repeated header keys -------------------------------------------------------------------
@pytest.mark.parametrize("key", ["MDF_name", "RNDF", "format_version", "creation_date"])
def test_mdf_repeated_header_key(tmp_path: Path, key: str) -> None:
    first = next(i for i, s in enumerate(MDF.split("\n"), 1) if s.startswith(key + " "))
    path = tmp_path / "m.mdf"
    path.write_text(MDF.replace("checkpoints\n", f"{key} again\ncheckpoints\n", 1))
    with pytest.raises(MdfError) as info:
        load_mdf(path)
    assert [(e.line, e.reason) for e in info.value.errors] == [(5, f"{key} repeated (first on line {first})")]


def test_rndf_repeated_header_key() -> None:
    err = _errors(MINI.replace("segment 1\n", "RNDF_name other\nsegment 1\n", 1))
    assert [(e.line, e.reason) for e in err.errors] == [(4, "RNDF_name repeated (first on line 1)")]


# -- 6. exit code of a failed write ------------------------------------------------------------
def test_draw_write_failure_exits_1(tmp_path: Path) -> None:
    src = tmp_path / "mini.rndf"
    src.write_text(MINI)
    png = tmp_path / "full.png"
    png.symlink_to("/dev/full")  # passes the up-front check, then every write fails (ENOSPC)
    out = _run("draw", src, "-o", png, "--width", "400")
    assert out.returncode == 1, out.stderr
    assert str(png) in out.stderr and "Traceback" not in out.stderr
