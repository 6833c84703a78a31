"""QA's scenario and `dexlaunch sim` defects: every bad scenario is refused as FILE:LINE: reason
when it is loaded (or its world built), never a traceback, a hang or a silently wrong world."""

from __future__ import annotations

import fcntl
import io
import json
import os
import resource
import signal
import subprocess
from pathlib import Path
from typing import get_args

import pytest

from hal.sim.ground_cache import cache_key, load_ground
from hal.sim.scenario import load_scenario
from hal.sim.world import World
from hal.sim.yaml_lines import ScenarioError
from tests.cli import assert_refused, dexlaunch
from tests.conftest import DATA

RNDF = DATA / "rndf" / "swri_site_visit.rndf"
HEAD = f"name: qa\nrndf: {RNDF}\npreset: plumbrook\n"  # lines 1-3; a test's own keys start at line 4


@pytest.fixture(autouse=True)
def _scratch_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DEXTER_SIM_CACHE", str(tmp_path / "cache"))


def _file(tmp_path: Path, extra: str, head: str = HEAD, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(head + extra)
    return p


def _mdf(tmp_path: Path, *checkpoints: int, name: str = "m.mdf") -> Path:
    p = tmp_path / name
    p.write_text("MDF_name m\nRNDF SwRI_Site_Visit_RNDF\ncheckpoints\n"
                 f"num_checkpoints {len(checkpoints)}\n" + "".join(f"{c}\n" for c in checkpoints)
                 + "end_checkpoints\nspeed_limits\nnum_speed_limits 0\nend_speed_limits\nend_file\n")
    return p


def _refused_at(path: Path, line: int, *needles: str) -> ScenarioError:
    """Loading the scenario and building its world fails at `line`, naming every needle."""
    with pytest.raises(ScenarioError) as exc:
        World(load_scenario(path))
    err = exc.value
    assert (err.path, err.line) == (str(path), line), str(err)
    for n in needles:
        assert n in err.reason, (n, str(err))
    return err


def _sim(*args: str | Path, **kw) -> subprocess.CompletedProcess[str]:
    return dexlaunch("sim", *args, timeout=120, **kw)


# 1 -------------------------------------------------------------------------------------------

def test_cache_key_covers_the_mdf_bytes(tmp_path: Path) -> None:
    mdf = _mdf(tmp_path, 1, 2)
    p = _file(tmp_path, f"route: {{mdf: {mdf}}}\n")
    before = cache_key(World(load_scenario(p)))
    _mdf(tmp_path, 5, 6)  # same path, another route (lane 1.2): another raster
    assert cache_key(World(load_scenario(p))) != before


# 2, 3, 7 ------------------------------------------------------------------------------------

def test_start_beyond_the_route_end_is_refused(tmp_path: Path) -> None:
    p = _file(tmp_path, "route: {lanes: ['1.1']}\nstart: {s: 100000}\n")
    err = _refused_at(p, 5, "start.s", "100000")
    length = World(load_scenario(_file(tmp_path, "route: {lanes: ['1.1']}\n", name="ok.yaml"))).route.curve.length
    assert f"{length:.1f} m" in err.reason


def test_route_lanes_that_are_not_joined_are_refused(tmp_path: Path) -> None:
    p = _file(tmp_path, 'route: {lanes: ["1.1", "3.2", "1.1"]}\n')
    _refused_at(p, 4, "1.1", "3.2", "exit")


@pytest.mark.parametrize("checkpoints", [(7,), (7, 7)], ids=["one", "same-twice"])
def test_zero_length_route_is_refused(tmp_path: Path, checkpoints: tuple[int, ...]) -> None:
    p = _file(tmp_path, f"route:\n  mdf: {_mdf(tmp_path, *checkpoints)}\n")
    _refused_at(p, 5, "route", "0 m")


# 4 -------------------------------------------------------------------------------------------

def test_file_duration_is_capped_like_the_option(tmp_path: Path) -> None:
    from dexlaunch.commands.sim import MAX_DURATION_S
    from hal.sim.scenario import MAX_DURATION_S as FILE_MAX

    assert FILE_MAX == MAX_DURATION_S
    _refused_at(_file(tmp_path, "duration: 3601\n"), 4, "duration", "3600")


def test_long_runs_print_progress(tmp_path: Path) -> None:
    from dexlaunch.commands.sim import Progress
    from hal.sim.runner import run_lockstep

    world = World(load_scenario(_file(tmp_path, "route: {lanes: ['1.1', '1.1']}\n")))
    out = io.StringIO()
    run_lockstep(world, "map", 3.0, progress=Progress(out, every_s=0.0))
    lines = out.getvalue().splitlines()
    assert len(lines) >= 3 and lines[-1].endswith("3/3 s simulated"), lines
    quiet = io.StringIO()
    run_lockstep(world, "map", 1.0, progress=Progress(quiet, every_s=60.0))
    assert quiet.getvalue() == ""  # a short run says nothing


# 5 -------------------------------------------------------------------------------------------

@pytest.mark.parametrize("extra, line, needle", [
    ("ground: {resolution: 0.006, max_cells: 100000000000}\n", 4, "ground.max_cells"),
    ("ground:\n  margin: 1000000\n", 5, "ground.margin"),
    ("pedestrians: 1000000\n", 4, "pedestrians"),
])
def test_unbounded_values_are_refused(tmp_path: Path, extra: str, line: int, needle: str) -> None:
    _refused_at(_file(tmp_path, extra), line, needle)


def test_ground_cache_lock_wait_is_bounded(tmp_path: Path) -> None:
    from hal.sim.ground_cache import GroundCacheError

    world = World(load_scenario(_file(tmp_path, "route: {lanes: ['1.1']}\n")))
    d = tmp_path / "cache"
    d.mkdir()
    lock = d / f"{cache_key(world)}.lock"
    with open(lock, "w") as held:  # another process's build that never ends
        fcntl.flock(held, fcntl.LOCK_EX)
        with pytest.raises(GroundCacheError, match=str(lock)):
            load_ground(world, d, lock_timeout=0.3)


# 6 -------------------------------------------------------------------------------------------

@pytest.mark.parametrize("extra, line, needle", [
    ("duration: .inf\n", 4, "duration"),
    ("start: {lateral: .nan}\n", 4, "start.lateral"),
    ("ground: {margin: .inf}\n", 4, "ground.margin"),
    ("map_error:\n  offset: [.nan, 0]\n", 5, "map_error.offset.0"),
    ("cameras:\n  front_center:\n    mount: {pitch: .nan}\n", 6, "cameras.front_center.mount.pitch"),
    ("gps: {bias: [0, .inf]}\n", 4, "gps.bias.1"),
])
def test_non_finite_values_are_refused(tmp_path: Path, extra: str, line: int, needle: str) -> None:
    _refused_at(_file(tmp_path, extra), line, needle, "finite")


# 8, 12 --------------------------------------------------------------------------------------

LANE_11 = ("lane 1.1\nnum_waypoints 3\nexit 1.1.3 1.1.1\n1.1.1 29.4460 -98.6070\n1.1.2 29.4462 -98.6070\n"
           "1.1.3 29.4464 -98.6071\nend_lane\n")


def _rndf(tmp_path: Path, num_lanes: int, lanes: str) -> Path:
    p = tmp_path / "r.rndf"
    p.write_text(f"RNDF_name mini\nnum_segments 1\nnum_zones 0\nsegment 1\nnum_lanes {num_lanes}\n{lanes}"
                 "end_segment\nend_file\n")
    return p


def test_rndf_without_lanes_is_refused(tmp_path: Path) -> None:
    rndf = _rndf(tmp_path, 0, "")
    _refused_at(_file(tmp_path, "", head=f"name: qa\nrndf: {rndf}\n"), 2, "no lanes", str(rndf))


def test_one_waypoint_lane_is_refused_with_its_id(tmp_path: Path) -> None:
    rndf = _rndf(tmp_path, 2, LANE_11 + "lane 1.2\nnum_waypoints 1\n1.2.1 29.4460 -98.6075\nend_lane\n")
    p = _file(tmp_path, "route: {lanes: ['1.1']}\n", head=f"name: qa\nrndf: {rndf}\n")
    _refused_at(p, 2, "lane 1.2", "1 waypoint")


def test_zone_checkpoint_in_a_route_is_named_unsupported(tmp_path: Path) -> None:
    rndf = DATA / "rndf" / "swri_site_visit_with_zones.rndf"
    p = _file(tmp_path, f"route: {{mdf: {_mdf(tmp_path, 1, 13)}}}\n", head=f"name: qa\nrndf: {rndf}\n")
    _refused_at(p, 3, "checkpoint 13", "zone", "not supported")


# 9 -------------------------------------------------------------------------------------------

def test_unknown_camera_is_refused_when_loaded(tmp_path: Path) -> None:
    from hal.sim.rig import DEFAULT_CAMERAS
    from hal.sim.scenario import CameraName

    assert set(get_args(CameraName)) == set(DEFAULT_CAMERAS)
    p = _file(tmp_path, "cameras:\n  front_middle: {lens_mm: 6}\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    assert exc.value.line == 5 and "front_middle" in exc.value.reason and "front_center" in exc.value.reason
    out = tmp_path / "cal"
    assert_refused(_sim("calibrations", p, "-o", out), f"{p}:5", "front_middle", "side_left")
    assert not out.exists()


# 10 ------------------------------------------------------------------------------------------

def _small_files() -> None:  # the child may write 4 kB per file, and a bigger write fails (EFBIG)
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))


@pytest.mark.parametrize("suffix", [".mcap", ".json"])
def test_failed_run_write_keeps_the_previous_file(tmp_path: Path, suffix: str) -> None:
    p = _file(tmp_path, "route: {lanes: ['1.1']}\n")
    out = tmp_path / f"run{suffix}"
    out.write_text("previous run\n")
    r = _sim("run", p, "-o", out, "--duration", "3", preexec_fn=_small_files)
    assert_refused(r, f"{out}", "cannot write", code=1)
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert out.read_text() == "previous run\n"
    assert sorted(x.name for x in tmp_path.iterdir() if x.name.startswith(".")) == []
    r = _sim("run", p, "-o", out, "--duration", "1")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["run"] == str(out) and out.read_bytes() != b"previous run\n"


# 11 ------------------------------------------------------------------------------------------

def test_unwritable_cache_folder_is_one_error_line(tmp_path: Path) -> None:
    p = _file(tmp_path, "route: {lanes: ['1.1']}\n")
    r = _sim("ground", p, env={**os.environ, "DEXTER_SIM_CACHE": "/proc/nope"})
    assert_refused(r, "/proc/nope", "DEXTER_SIM_CACHE", code=1)
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


# 13 ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("extra, line, needles", [
    ("route:\n  lanes: ['1.1', '9.9']\n", 5, ["9.9"]),
    ("route:\n  lanes: ['x']\n", 5, ["'x'"]),
    ("seeds:\n  world: -1\n", 5, ["seeds.world"]),
    ("base_dir: /etc\n", 4, ["base_dir"]),
    ("path: /etc/x\n", 4, ["path"]),
    (f"route: {{lanes: ['1.1'], mdf: {DATA / 'rndf' / 'swri_site_visit.mdf'}}}\n", 4, ["lanes", "mdf"]),
    ("segment_presets:\n  9: nqe\n", 5, ["segment 9", "1, 2, 3"]),
    ("gps:\n  dropouts: [[5, 1]]\n", 5, ["gps.dropouts.0"]),
    ("cameras:\n  side_left:\n    mount: {z: -1}\n", 6, ["cameras.side_left.mount.z"]),
    ("lidar: {mount: {z: -1}}\n", 4, ["lidar.mount.z"]),
])
def test_more_bad_values_are_refused_with_a_line(tmp_path: Path, extra: str, line: int, needles: list[str]) -> None:
    _refused_at(_file(tmp_path, extra), line, *needles)


def test_route_lane_error_has_a_line_on_the_command_line(tmp_path: Path) -> None:
    p = _file(tmp_path, "route:\n  lanes: ['1.1', '9.9']\n")
    assert_refused(_sim("run", p, "-o", tmp_path / "r.json"), f"{p}:5:", "9.9")


# 14 ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["../x", "/etc/x", "a/b", ".hidden", "a b", "''"])
def test_unsafe_scenario_names_are_refused(tmp_path: Path, name: str) -> None:
    _refused_at(_file(tmp_path, "", head=f"rndf: {RNDF}\nname: {name}\n"), 2, "name")


def test_safe_scenario_name_is_accepted(tmp_path: Path) -> None:
    assert load_scenario(_file(tmp_path, "", head=f"rndf: {RNDF}\nname: qa-1.b_2\n")).name == "qa-1.b_2"
