"""`dexlaunch eval` on damaged run files: a killed recorder's file (no summary), a stock MCAP
file cut inside its footer, a damaged chunk in the middle, and a folder given as the log."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hal.sim.poselog import LogError, read_true_poses, write_mcap
from logs.mcapfile import McapLogWriter
from logs.meta import schema_json
from logs.reader import LogReader
from tests.conftest import REPO
from tests.sim.worlds import straight_world
from topics import codec
from topics.messages import TruePose

N = 200


def _poses(world) -> list[TruePose]:
    lane = world.lanes[(1, 1)]
    x0 = float(lane.points[:, 0].mean())
    out = []
    for k in range(N):
        north = -50.0 + k * 0.5
        lat, lon = world.to_latlon(np.array([[x0, north]]))
        out.append(TruePose(stamp=10**9 + k * 50_000_000, x=x0, y=north, heading=0.0,
                            latitude=float(lat[0]), longitude=float(lon[0])))
    return out


@pytest.fixture
def run(tmp_path: Path) -> tuple[Path, Path, list[TruePose]]:
    """A scenario and a recorder-style run file (small chunks), with its poses."""
    world = straight_world(tmp_path, "plumbrook")
    scen = tmp_path / "s.yaml"
    scen.write_text(f"name: s\nrndf: {tmp_path / 'straight.rndf'}\npreset: plumbrook\n"
                    "route: {lanes: ['1.1']}\nlane_width: 3.6\n")
    poses = _poses(world)
    log = tmp_path / "run.mcap"
    w = McapLogWriter(str(log), chunk_bytes=2048)
    ch = w.channel("dex/truth/pose", TruePose.SCHEMA, schema_data=schema_json(TruePose.SCHEMA))
    for p in poses:
        w.write(ch, p.stamp, p.stamp, codec.encode(p))
    w.close()
    return scen, log, poses


def dex_eval(log: Path, scen: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dexlaunch", "eval", str(log), "--scenario",
                           str(scen)], capture_output=True, text=True, timeout=120, cwd=REPO)


def middle_chunk(log: Path):
    with LogReader(str(log)) as r:
        refs = sorted(r.contents.chunks, key=lambda c: c.offset)
    assert len(refs) >= 5
    return refs[len(refs) // 2]


def test_killed_recorders_file_is_scored_up_to_the_damage(run, tmp_path: Path) -> None:
    scen, log, _poses_ = run
    mid = middle_chunk(log)
    cut = tmp_path / "killed.mcap"
    cut.write_bytes(log.read_bytes()[: mid.offset + mid.length // 2])  # no summary, no footer
    r = dex_eval(cut, scen)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert f"killed.mcap: cut off inside a record at byte {mid.offset}" in r.stderr
    card = json.loads(r.stdout.splitlines()[0])
    assert 0 < card["samples"] < N


def test_stock_mcap_file_cut_in_its_footer_is_read(run, tmp_path: Path) -> None:
    scen, _log, poses = run
    whole = tmp_path / "stock.mcap"
    write_mcap(whole, {"dex/truth/pose": poses})
    cut = tmp_path / "stock_cut.mcap"
    cut.write_bytes(whole.read_bytes()[:-20])  # the footer is cut: get_summary() raises
    damage: list[str] = []
    assert len(read_true_poses(cut, damage=damage)) == N
    assert damage and "byte" in damage[0]
    r = dex_eval(cut, scen)
    assert r.returncode == 1, r.stderr
    assert "stock_cut.mcap" in r.stderr and "byte" in r.stderr
    assert json.loads(r.stdout.splitlines()[0])["samples"] == N


def test_damaged_middle_chunk_warns_and_exits_1(run, tmp_path: Path) -> None:
    scen, log, _poses_ = run
    mid = middle_chunk(log)
    b = bytearray(log.read_bytes())
    b[mid.offset + mid.length // 2] ^= 0xFF
    bad = tmp_path / "flipped.mcap"
    bad.write_bytes(bytes(b))
    r = dex_eval(bad, scen)
    assert r.returncode == 1, r.stderr
    assert f"flipped.mcap: damaged chunk at byte {mid.offset}" in r.stderr
    card = json.loads(r.stdout.splitlines()[0])
    assert 0 < card["samples"] < N and card["damage"]


def test_intact_file_still_exits_0_and_a_folder_is_named(run, tmp_path: Path) -> None:
    scen, log, _poses_ = run
    r = dex_eval(log, scen)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.splitlines()[0])["samples"] == N
    folder = tmp_path / "adir.mcap"
    folder.mkdir()
    with pytest.raises(LogError, match="is a directory"):
        read_true_poses(folder)
    d = dex_eval(folder, scen)
    assert d.returncode == 2 and "adir.mcap: is a directory" in d.stderr, d.stderr
