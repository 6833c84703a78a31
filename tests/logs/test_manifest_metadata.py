"""A recorder placed by a manifest stores that manifest in its log's metadata."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import yaml

from logs.reader import LogReader
from tests.conftest import REPO, free_port


def test_launched_recorder_stores_the_manifest(tmp_path: Path) -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    out = tmp_path / "run.mcap"
    man = tmp_path / "rec.yaml"
    man.write_text(yaml.safe_dump({
        "session": "meta", "computers": [{"name": "pc", "listen": [ep]}],
        "modules": [{"name": "tick", "entry": "tests.bus.sample_modules:Ticker", "computer": "pc"}],
        "recorders": [{"computer": "pc", "name": "rec", "dir": str(tmp_path),
                       "params": {"autostart": True, "path": str(out)}}],
    }, sort_keys=False))
    r = subprocess.run([sys.executable, "-m", "dexlaunch", "up", str(man), "--plain",
                        "--duration", "4", "--log-dir", str(tmp_path / "logs")],
                       cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    with LogReader(str(out)) as rd:
        meta = rd.metadata()
        assert rd.damage is None
        assert meta["manifest_path"] == str(man.resolve())
        assert "session: meta" in meta["manifest"] and meta["computer"] == "pc"
        assert meta["git_revision"]
        assert any(m.topic == "dex/detect/ticker/lines" for m in rd.messages())
