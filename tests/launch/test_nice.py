"""A module's `nice` lowers its CPU priority, whether the zygote forks it or it is exec'd."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import free_port
from tests.launch.helpers import LauncherProc, write_manifest


def nice_of(pid: int) -> int:
    stat = Path(f"/proc/{pid}/stat").read_text()
    return int(stat.rsplit(")", 1)[1].split()[16])  # field 19, counted after the command name


@pytest.mark.parametrize("how", ["zygote", "exec"])
def test_nice_is_applied(tmp_path: Path, how: str) -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    man = write_manifest(tmp_path / "nice.yaml", "nice", [{"name": "pc", "listen": [ep]}], [
        {"name": "low", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc", "nice": 7},
        {"name": "normal", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc"}])
    la = LauncherProc(man, *(["--no-zygote"] if how == "exec" else []), log_dir=tmp_path / "logs")
    try:
        assert la.wait_line("pc/low: running", 20) and la.wait_line("pc/normal: running", 20), la.text()
        base = nice_of(la.proc.pid)
        assert nice_of(la.started()["low"][0]) == base + 7
        assert nice_of(la.started()["normal"][0]) == base
        assert la.stop() == 0
    finally:
        la.close()
