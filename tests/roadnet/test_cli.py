"""`dexlaunch rndf info|draw` as a real subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

from tests.conftest import DATA

RNDF = DATA / "rndf"


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "rndf", *args],
                          capture_output=True, text=True, timeout=60)


def test_info_json_counts() -> None:
    out = _run("info", str(RNDF / "swri_site_visit_with_zones.rndf"), "--json")
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    assert {k: got[k] for k in ("segments", "zones", "lanes", "exits", "checkpoints", "stops", "spots")} == {
        "segments": 3, "zones": 3, "lanes": 6, "exits": 28, "checkpoints": 13, "stops": 4, "spots": 1}
    assert got["waypoints"] == 60 and len(got["warnings"]) == 1


def test_info_mdf_with_rndf() -> None:
    out = _run("info", str(RNDF / "swri_site_visit.mdf"), "--rndf", str(RNDF / "swri_site_visit.rndf"), "--json")
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    assert got["checkpoints"] == [7, 8, 9, 1]
    assert got["checkpoint_waypoints"] == ["1.2.12", "1.2.17", "2.1.2", "1.1.3"]
    assert [s["max_mph"] for s in got["speed_limits"]] == [25, 25, 25]


def test_info_error_is_file_line_without_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "bad.rndf"
    bad.write_text((RNDF / "darpa_sample_rndf_rev1.5.rndf").read_text().replace("num_zones 1", "num_zones 2"))
    out = _run("info", str(bad))
    assert out.returncode == 2
    assert f"{bad}:12: num_zones says 2 but 1 found" in out.stderr
    assert "Traceback" not in out.stderr
    missing = _run("info", str(tmp_path / "none.rndf"))
    assert missing.returncode == 2 and "cannot read" in missing.stderr and "Traceback" not in missing.stderr


def test_draw_writes_a_map(tmp_path: Path) -> None:
    png = tmp_path / "map.png"
    out = _run("draw", str(RNDF / "darpa_sample_rndf_rev1.5.rndf"), "-o", str(png), "--width", "800")
    assert out.returncode == 0, out.stderr
    img = cv2.imread(str(png))
    assert img is not None and img.shape[1] == 800
    # Stops are red, checkpoints green, exits orange: all three colours are present.
    b, g, r = (img[..., i].astype(int) for i in range(3))
    assert np.count_nonzero((r > 180) & (g < 60) & (b < 60)) > 50
    assert np.count_nonzero((g > 120) & (r < 60) & (b < 60)) > 50
    assert np.count_nonzero((r > 200) & (g > 100) & (g < 180) & (b < 60)) > 50
