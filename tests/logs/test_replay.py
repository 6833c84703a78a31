"""Replay of one module against a log: lockstep on log time, identical runs, compare."""

from __future__ import annotations

import hashlib
from pathlib import Path

from logs.merge import merge
from logs.reader import LogReader
from logs.replay import run_replay
from tests.logs.conftest import T0, dexlaunch, synthetic_log
from tests.logs.sample_modules import Scaler
from topics import codec
from topics.messages import LineReport

ENTRY = "tests.logs.sample_modules:Scaler"


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_steps_on_log_time_with_latest_input_timeouts(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "in.mcap", seconds=10, hz=50)
    res = run_replay(Scaler, [str(log)], params={"gain": 3.0, "rate_hz": 10.0})
    scaled = [o for o in res.outputs if o.topic == "dex/detect/scaled/lines"]
    summary = [codec.decode(LineReport, o.data) for o in res.outputs
               if o.topic == "dex/detect/summary/lines"]
    assert len(scaled) == 500 and res.errors == 0
    first = codec.decode(LineReport, scaled[0].data)
    assert abs(first.fits[0].c - 3.0 * (-1.8 + 0.01)) < 1e-12 and first.stamp == 1
    # steps at t0, t0+0.1 s, ... on log time: stamps are exact multiples of the period
    assert [s.stamp - T0 for s in summary[:3]] == [0, 100_000_000, 200_000_000]
    assert len(summary) == 100
    # contexts stop from 4.0 s to 4.8 s: with the 0.5 s timeout the input is stale from 4.4 s
    by_t = {(s.stamp - T0) // 100_000_000: s.fits[0].c for s in summary}
    assert by_t[43] > 0 and by_t[45] == 0.0 and by_t[47] == 0.0 and by_t[49] > 0
    # the step at 1.0 s counts the reports at 0.00 .. 1.00 s: a message at the same log time
    # as a step comes first
    assert summary[10].fits[0].valid_length == 51


def test_two_runs_write_identical_files_and_compare_finds_changes(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "in.mcap", seconds=4, hz=50)
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    for out in (a, b):
        r = dexlaunch("replay", ENTRY, str(log), "-o", str(out))
        assert r.returncode == 0, r.stderr
    assert digest(a) == digest(b)
    with LogReader(str(a)) as rd:
        assert rd.metadata()["replay_of"] == ENTRY and rd.damage is None
    # A log holding inputs and the outputs "recorded" with gain 2: the same module matches...
    recorded = tmp_path / "recorded.mcap"
    merge([log, a], str(recorded))
    same = dexlaunch("replay", ENTRY, str(recorded), "--compare")
    assert same.returncode == 0 and "outputs match" in same.stdout, same.stdout + same.stderr
    # ...and a changed gain is found, with the topic, message and field named.
    diff = dexlaunch("replay", ENTRY, str(recorded), "--compare", "--params", '{"gain": 2.001}')
    assert diff.returncode == 1
    assert "dex/detect/scaled/lines #0 fits[0].c" in diff.stdout
    # within a tolerance it matches again
    tol = dexlaunch("replay", ENTRY, str(recorded), "--compare", "--params", '{"gain": 2.001}',
                    "--atol", "0.01")
    assert tol.returncode == 0, tol.stdout


def test_bad_module_and_params_are_clear_errors(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "in.mcap", seconds=0.5, hz=50)
    for args, word in ((["tests.logs.nothing:X"], "tests.logs.nothing"),
                       (["justaname"], "--manifest"),
                       ([ENTRY, "--params", '{"gain": "big"}'], "gain"),
                       ([ENTRY, "--params", "{oops"], "--params")):
        r = dexlaunch("replay", *args[:1], str(log), *args[1:])
        assert r.returncode == 2 and word in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_module_by_name_in_a_manifest_uses_its_params(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "in.mcap", seconds=1, hz=50)
    manifest = tmp_path / "m.yaml"
    manifest.write_text(
        "session: t\n"
        "computers:\n  - name: local\n    listen: [tcp/127.0.0.1:7447]\n"
        "modules:\n"
        "  - name: scaler\n"
        f"    entry: {ENTRY}\n"
        "    computer: local\n"
        "    params: {gain: 5.0}\n")
    by_name = tmp_path / "by_name.mcap"
    r = dexlaunch("replay", "scaler", str(log), "--manifest", str(manifest), "-o", str(by_name))
    assert r.returncode == 0, r.stderr
    direct = tmp_path / "direct.mcap"
    assert dexlaunch("replay", ENTRY, str(log), "--params", '{"gain": 5.0}', "--name",
                     "scaler", "-o", str(direct)).returncode == 0
    with LogReader(str(by_name)) as a, LogReader(str(direct)) as b:
        assert [m.data for m in a.messages()] == [m.data for m in b.messages()]
        first = next(m for m in a.messages() if m.topic == "dex/detect/scaled/lines")
    assert abs(codec.decode(LineReport, first.data).fits[0].c - 5.0 * (-1.8 + 0.01)) < 1e-12
    missing = dexlaunch("replay", "nobody", str(log), "--manifest", str(manifest))
    assert missing.returncode == 2 and "scaler" in missing.stderr and "nobody" in missing.stderr
