"""`dexlaunch sick-emulator`: help, bad input, and a clean exit that removes the symlink."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dexlaunch.cli import main
from hal.sick.emulator.scene import RecordedScans
from hal.sick.node import IDENTITY, calibration_id
from tests.conftest import REPO

ENV = dict(os.environ, PYTHONPATH=str(REPO))


def test_help_explains_the_options(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as done:
        main(["sick-emulator", "--help"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    for word in ("--link", "--faults", "--scene", "--baud", "pseudo-terminal"):
        assert word in out


def test_bad_input_exits_2_naming_the_value(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sick-emulator", "--link", str(tmp_path / "lms"), "--faults", "crc=2"]) == 2
    assert "crc=2" in capsys.readouterr().err
    bad = tmp_path / "scans.npz"
    np.savez(bad, ranges=np.zeros((3, 10)), reflectivity=np.zeros((3, 10)))
    assert main(["sick-emulator", "--link", str(tmp_path / "lms"), "--scene", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "(N, 181)" in err
    regular = tmp_path / "file"
    regular.write_text("keep me")
    assert main(["sick-emulator", "--link", str(regular)]) == 2  # bad input: before, 1
    assert "not a symlink" in capsys.readouterr().err
    assert regular.read_text() == "keep me"


def test_recorded_scene_and_clean_exit(tmp_path: Path) -> None:
    rec = tmp_path / "scans.npz"
    np.savez(rec, ranges=np.full((2, 181), 7.5), reflectivity=np.full((2, 181), 9))
    r, f = RecordedScans(rec)(3)
    assert r[0] == 7.5 and f[0] == 9
    link = tmp_path / "lms"
    proc = subprocess.Popen([sys.executable, "-m", "dexlaunch", "sick-emulator", "--link",
                             str(link), "--scene", str(rec)], env=ENV, stderr=subprocess.PIPE,
                            text=True)
    try:
        deadline = time.monotonic() + 15
        while not link.is_symlink() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert link.is_symlink()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(10)
    assert proc.returncode == 0 and not link.exists()


def test_node_calibration_id() -> None:
    assert calibration_id("") == IDENTITY
    with pytest.raises(ValueError, match="nope.yaml"):
        calibration_id("/nonexistent/nope.yaml")
