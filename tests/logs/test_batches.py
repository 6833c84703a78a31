"""Batches: recorders placed as modules start and stop together, files per computer, merge."""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from logs.reader import LogReader
from tests.conftest import wait_until
from tests.logs.conftest import DEX, Statuses, dexlaunch
from topics.bus import ENV_BUS, BusConfig

LINES = "dex/detect/peer/lines"


def recorder(procs, ep: str, name: str, computer: str, out_dir: Path):
    env = dict(os.environ, **{ENV_BUS: BusConfig(connect=[ep]).to_json()})
    params = {"out_dir": str(out_dir), "topics": ["dex/detect/**"], "chunk_size_mb": 0.1}
    return procs([sys.executable, "-m", "topics.runtime", "logs.recorder:Recorder", "--name",
                  name, "--computer", computer, "--params", json.dumps(params)], env=env)


def latest_message(statuses: Statuses, name: str) -> str:
    msgs = [s.message for s in statuses if s.module == name]
    return msgs[-1] if msgs else ""


def test_log_start_stop_drives_every_recorder_then_merge(hub, procs, publishers,
                                                         tmp_path: Path) -> None:
    bus, ep = hub
    statuses = Statuses(bus, "rec_")
    recs = [recorder(procs, ep, f"rec_{c}", c, tmp_path) for c in ("pcA", "pcB")]
    assert wait_until(lambda: statuses.modules() == {"rec_pcA", "rec_pcB"}, 20)
    assert all(latest_message(statuses, f"rec_{c}") == "idle" for c in ("pcA", "pcB"))
    r = dexlaunch("log", "start", "--batch", "curve1", "--connect", ep)
    assert r.returncode == 0 and "curve1" in r.stdout, r.stderr
    assert "2 recorder(s) confirmed: rec_pcA (pcA), rec_pcB (pcB)" in r.stdout, r.stdout
    assert wait_until(lambda: all(latest_message(statuses, f"rec_{c}").startswith(
        "batch curve1") for c in ("pcA", "pcB")), 10)
    pub = publishers("lines", ep, 100, 200.0)
    pub.expect("ready")
    pub.send("go")
    pub.expect("done")
    assert wait_until(lambda: all("100 msgs" in latest_message(statuses, f"rec_{c}")
                                  for c in ("pcA", "pcB")), 10)
    r = dexlaunch("log", "stop", "--connect", ep, "--wait", "0")
    assert r.returncode == 0 and "asked every recorder to stop" in r.stdout
    assert wait_until(lambda: all(latest_message(statuses, f"rec_{c}") == "idle"
                                  for c in ("pcA", "pcB")), 10)
    files = sorted(p.name for p in (tmp_path / "curve1").iterdir())
    assert files == ["pcA.mcap", "pcB.mcap"]
    for c in ("pcA", "pcB"):
        with LogReader(str(tmp_path / "curve1" / f"{c}.mcap")) as rd:
            assert rd.damage is None and rd.metadata()["computer"] == c
            assert rd.metadata()["batch"] == "curve1"
            assert [m.publish_time for m in rd.messages()] == list(range(1, 101))
    merged = tmp_path / "curve1.mcap"
    m = dexlaunch("log", "merge", str(tmp_path / "curve1"), "-o", str(merged))
    assert m.returncode == 0, m.stderr
    with LogReader(str(merged)) as rd:
        times = [x.log_time for x in rd.messages()]
        assert len(times) == 200 and times == sorted(times)
    info = dexlaunch("log", "info", str(merged))
    assert info.returncode == 0 and LINES in info.stdout and "200 msgs" in info.stdout
    for p in recs:
        p.proc.terminate()
        assert p.proc.wait(10) == 0


def test_split_by_size_names_the_files_in_order(hub, procs, publishers, tmp_path: Path) -> None:
    _bus, ep = hub
    statuses = Statuses(_bus, "record-")
    out = tmp_path / "s.mcap"
    rec = procs([*DEX, "record", "-o", str(out), "--connect", ep, "--split-size", "1.5",
                 "--chunk-size", "0.5", "--compression", "none", "--topics", "dex/camera/**"])
    assert wait_until(lambda: len(statuses) >= 1, 20)
    pub = publishers("frames", ep, 8, 30.0)
    pub.expect("ready")
    pub.send("go")
    pub.expect("done")
    time.sleep(0.5)  # the last frames reach the recorder
    rec.proc.terminate()
    code, stdout, stderr = rec.finish(20)
    assert code == 0, stderr
    names = sorted(p.name for p in tmp_path.glob("s*.mcap"))
    assert names[0] == "s.mcap" and names[1] == "s_001.mcap" and len(names) >= 3
    seqs: list[int] = []
    for name in names:
        with LogReader(str(tmp_path / name)) as rd:
            seqs += [m.publish_time for m in rd.messages()]
    assert seqs == list(range(1, 9))
