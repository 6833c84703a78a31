"""RNDF/MDF edge cases on edited copies of the real files: widths, a byte order mark, infinite
or repeated speed limits, the line of the RNDF-name warning, and `rndf draw --width`."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from modules.roadnet import MdfError, RndfError, check_mdf_against, load_mdf, load_rndf
from tests.conftest import DATA

RNDF = DATA / "rndf"
SAMPLE = RNDF / "darpa_sample_rndf_rev1.5.rndf"
SWRI, SWRI_MDF = RNDF / "swri_site_visit.rndf", RNDF / "swri_site_visit.mdf"


def _run(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "rndf", *map(str, args)],
                          capture_output=True, text=True, timeout=60)


def _edited(src: Path, dst: Path, pattern: str, repl: str, count: int = 0) -> Path:
    data = src.read_bytes()
    new, n = re.subn(pattern.encode(), repl.encode(), data, count=count, flags=re.M)
    assert n > 0, f"{pattern!r} not in {src}"
    dst.write_bytes(new)
    return dst


@pytest.mark.parametrize("width", ["-12", "0"])
def test_lane_width_must_be_positive(tmp_path: Path, width: str) -> None:
    bad = _edited(SAMPLE, tmp_path / "n.rndf", r"^lane_width  12", f"lane_width  {width}", count=1)
    with pytest.raises(RndfError) as exc:
        load_rndf(bad)
    assert exc.value.reason.startswith("lane_width must be positive") and width in exc.value.reason
    assert exc.value.text == f"lane_width {width}"
    out = _run("info", bad)
    assert out.returncode == 2 and f"{bad}:{exc.value.line}: lane_width" in out.stderr
    assert "Traceback" not in out.stderr


def test_spot_width_must_be_positive(tmp_path: Path) -> None:
    bad = _edited(SAMPLE, tmp_path / "s.rndf", r"^spot_width\s+\S+", "spot_width  -1", count=1)
    with pytest.raises(RndfError, match="spot_width must be positive"):
        load_rndf(bad)


def test_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    bom = tmp_path / "bom.rndf"
    bom.write_bytes(b"\xef\xbb\xbf" + SAMPLE.read_bytes())
    assert load_rndf(bom).counts() == load_rndf(SAMPLE).counts()
    out = _run("info", bom, "--json")
    assert out.returncode == 0, out.stderr
    mdf = tmp_path / "bom_mission"  # no .mdf suffix: recognised by its first keyword
    mdf.write_bytes(b"\xef\xbb\xbf" + SWRI_MDF.read_bytes())
    assert load_mdf(mdf).checkpoints == load_mdf(SWRI_MDF).checkpoints
    out = _run("info", mdf, "--json")
    assert out.returncode == 0 and '"checkpoints"' in out.stdout, out.stderr


@pytest.mark.parametrize("value", ["1e999", "inf", "nan"])
def test_mdf_speed_must_be_finite(tmp_path: Path, value: str) -> None:
    bad = _edited(SWRI_MDF, tmp_path / "inf.mdf", r"^2\t0\t25", f"2\t0\t{value}")
    with pytest.raises(MdfError) as exc:
        load_mdf(bad)
    assert "max_speed must be finite" in exc.value.reason and value in exc.value.reason
    out = _run("info", bad)
    assert out.returncode == 2 and f"{bad}:{exc.value.line}: max_speed" in out.stderr


def test_mdf_repeated_speed_limit_is_an_error(tmp_path: Path) -> None:
    bad = _edited(SWRI_MDF, tmp_path / "dup.mdf", r"^3\t0\t25", "2\t0\t20")
    with pytest.raises(MdfError) as exc:
        load_mdf(bad)
    first = next(i for i, t in enumerate(SWRI_MDF.read_text().splitlines(), 1) if t.startswith("2\t0\t25"))
    assert exc.value.line == first + 1
    assert f"second speed limit for segment/zone 2 (first on line {first})" in exc.value.reason


def test_rndf_name_mismatch_warning_is_at_the_rndf_line(tmp_path: Path) -> None:
    other = _edited(SWRI_MDF, tmp_path / "other.mdf", r"^RNDF\t.*$", "RNDF\tOther_RNDF")
    mdf = load_mdf(other)
    check_mdf_against(mdf, load_rndf(SWRI))
    [warning] = mdf.warnings
    assert warning.line == 2 and "Other_RNDF" in warning.reason


@pytest.mark.parametrize("width, needle", [("100000", "<= 20000"), ("150", ">= 200"), ("1.5", "whole number")])
def test_draw_width_is_bounded(tmp_path: Path, width: str, needle: str) -> None:
    png = tmp_path / "d.png"
    out = _run("draw", SAMPLE, "-o", png, "--width", width)
    assert out.returncode == 2 and "--width" in out.stderr and needle in out.stderr and width in out.stderr
    assert "Traceback" not in out.stderr and not png.exists()


def test_draw_refuses_an_unwritable_output_before_drawing(tmp_path: Path) -> None:
    out = _run("draw", SAMPLE, "-o", tmp_path / "nodir" / "d.png")
    assert out.returncode == 2 and "nodir" in out.stderr and "does not exist" in out.stderr
