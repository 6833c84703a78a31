"""Modules whose code imports cv2 are still forked by the zygote: cv2 bundles its own OpenBLAS,
which started a thread pool when the zygote imported a camera or detector entry, so the zygote
was no longer single-threaded and every module of a real manifest was exec'd instead (the
simulated stack's 20 modules took 5.0 s to be live, 1.4 s forked)."""

from __future__ import annotations

from pathlib import Path

from tests.conftest import REPO, free_port
from tests.launch.helpers import LauncherProc, write_manifest


def test_a_cv2_module_is_forked_from_the_zygote(tmp_path: Path) -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    cal = REPO / "manifests" / "calib" / "sim" / "front_left.yaml"
    man = write_manifest(tmp_path / "cv.yaml", "cv", [{"name": "pc", "listen": [ep]}], [
        {"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc"},
        {"name": "rake", "entry": "modules.rake_edge.node:RakeEdgeNode", "computer": "pc",
         "params": {"camera": "front_left", "calibration": str(cal)}}])
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line("pc/tick: running", 20) and la.wait_line("pc/rake: running", 20), la.text()
        for name in ("tick", "rake"):
            pid = la.started()[name][0]
            # A fork keeps the launcher's command line and takes the module's name; an exec'd
            # module would be `python -m topics.runtime ...` named python.
            assert b"-m\0topics.runtime" not in Path(f"/proc/{pid}/cmdline").read_bytes(), name
            assert Path(f"/proc/{pid}/comm").read_text().strip() == f"dex:{name}"
        assert la.stop() == 0
    finally:
        la.close()


def test_an_entry_that_starts_a_thread_is_said_and_still_runs(tmp_path: Path) -> None:
    """If an entry's import leaves the zygote with a thread, the launcher says so and starts
    the modules as fresh interpreters instead of forking."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    man = write_manifest(tmp_path / "th.yaml", "th", [{"name": "pc", "listen": [ep]}], [
        {"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc"},
        {"name": "threaded", "entry": "tests.launch.threaded_import:Threaded", "computer": "pc"}])
    la = LauncherProc(man, log_dir=tmp_path / "logs")
    try:
        assert la.wait_line("pc/threaded: running", 30) and la.wait_line("pc/tick: running", 30), la.text()
        assert "modules start as fresh interpreters" in la.text(), la.text()
        pid = la.started()["tick"][0]
        assert b"-m\0topics.runtime" in Path(f"/proc/{pid}/cmdline").read_bytes()
        assert la.stop() == 0
    finally:
        la.close()
