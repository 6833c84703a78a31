"""`dexlaunch sick-emulator` option checks: a bad --link, repeated faults and non-finite
numbers are refused (exit 2) before a pty is made or anything is printed as running."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from hal.sick.emulator.faults import Faults, FaultSpecError
from tests.conftest import REPO


def emulator(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "sick-emulator", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=30)


def refused(*args: str) -> str:
    r = emulator(*args)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and " Bd on " not in r.stderr, r.stderr
    return r.stderr


def test_link_in_a_missing_folder(tmp_path: Path) -> None:
    err = refused("--link", str(tmp_path / "nodir" / "lms"))
    assert f"the folder '{tmp_path / 'nodir'}' does not exist" in err
    assert not (tmp_path / "nodir").exists()


def test_empty_link() -> None:
    assert "--link is empty" in refused("--link", "")


def test_link_that_is_a_folder(tmp_path: Path) -> None:
    assert "is a folder" in refused("--link", str(tmp_path))
    assert "not a folder" in refused("--link", f"{tmp_path}/")


def test_link_under_a_file(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    assert "is not a folder" in refused("--link", str(tmp_path / "f" / "lms"))


def test_repeated_fault_kind(tmp_path: Path) -> None:
    err = refused("--link", str(tmp_path / "lms"), "--faults", "crc=0.1,crc=0.2")
    assert "crc" in err and "given twice" in err
    with pytest.raises(FaultSpecError, match="given twice"):
        Faults.parse("drop=0.1, drop=0.1")


def test_nan_fault_probability() -> None:
    with pytest.raises(FaultSpecError, match="nan"):
        Faults.parse("crc=nan")


@pytest.mark.parametrize("opt", [["--mode-change-s", "nan"], ["--mode-change-s", "inf"],
                                 ["--height", "nan"], ["--pitch", "inf"], ["--seed", "-1"],
                                 ["--pitch", "0"], ["--pitch", "91"], ["--height", "-1"]])
def test_non_finite_numbers(tmp_path: Path, opt: list[str]) -> None:
    err = refused("--link", str(tmp_path / "lms"), *opt)
    assert opt[0] in err
    assert not (tmp_path / "lms").exists()
