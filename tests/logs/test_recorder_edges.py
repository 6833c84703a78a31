"""The recorder's edges: a malformed sample, names that are taken, no session, standalone
`dexlaunch record` and the batch commands, bad endpoints."""

from __future__ import annotations

import os
import socket
import subprocess
import threading
import time
from pathlib import Path

import msgpack
import pytest

from logs.mcapfile import LogWriteError
from logs.reader import LogReader
from logs.recording import Recording, RecordingOptions
from tests.conftest import REPO, free_port
from tests.logs.conftest import DEX, T0, dexlaunch, line_report
from topics import codec

TOPIC = "dex/detect/peer/lines"


def _offer_reports(rec: Recording, first: int, n: int) -> None:
    for i in range(first, first + n):
        rec.offer(TOPIC, codec.encode(line_report(i)), None, T0 + i * 1_000_000)


def _topics_count(path: Path) -> int:
    r = LogReader(str(path))
    assert r.damage is None, r.damage
    return sum(1 for _ in r.messages())


def test_a_broken_out_of_band_header_is_counted_and_the_recording_goes_on(tmp_path: Path) -> None:
    # Valid msgpack, a codec envelope, but its array map has no "shape": before, the writer
    # thread died on a KeyError and everything after it was lost, with "0 malformed".
    bad_header = msgpack.packb(["dex.CameraFrame", 1, 0, {"stamp": 1, "data": {"__nd__": "u1",
                                                                          "oob": 0}}])
    rec = Recording(tmp_path / "r.mcap", RecordingOptions())
    _offer_reports(rec, 1, 5)
    rec.offer("dex/camera/x/frame", b"\0" * 64, bad_header, T0 + 10_000_000)
    _offer_reports(rec, 20, 5)
    rec.stop()
    assert rec.error is None
    assert rec.stats.malformed == 1
    assert rec.stats.written == 10
    assert _topics_count(tmp_path / "r.mcap") == 10


def test_a_recording_never_replaces_a_file(tmp_path: Path) -> None:
    base = tmp_path / "sim.mcap"
    base.write_bytes(b"an earlier recording")
    with pytest.raises(LogWriteError, match="exists already"):
        Recording(base, RecordingOptions(on_exists="refuse"))
    assert base.read_bytes() == b"an earlier recording"

    rec = Recording(base, RecordingOptions(on_exists="next"))
    _offer_reports(rec, 1, 3)
    rec.stop()
    assert rec.stats.files == [str(tmp_path / "sim-2.mcap")]
    assert base.read_bytes() == b"an earlier recording"
    assert _topics_count(tmp_path / "sim-2.mcap") == 3


def test_recordings_started_at_once_on_one_name_get_a_file_each(tmp_path: Path) -> None:
    base = tmp_path / "rec-20261213-041722.mcap"
    recs: list[Recording] = []
    lock = threading.Lock()

    def start() -> None:
        r = Recording(base, RecordingOptions(on_exists="next"))
        with lock:
            recs.append(r)

    threads = [threading.Thread(target=start) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=30)
    assert len(recs) == 4
    for k, r in enumerate(recs):
        _offer_reports(r, 1 + 10 * k, 2 + k)
        r.stop()
    files = {r.stats.files[0] for r in recs}
    assert len(files) == 4
    for r, k in zip(recs, range(4), strict=True):
        assert _topics_count(Path(r.stats.files[0])) == 2 + k


def test_a_stale_split_is_left_alone(tmp_path: Path) -> None:
    (tmp_path / "run_001.mcap").write_bytes(b"stale split of another run")
    rec = Recording(tmp_path / "run.mcap", RecordingOptions(split_bytes=1))
    _offer_reports(rec, 1, 3)
    rec.stop()
    assert (tmp_path / "run_001.mcap").read_bytes() == b"stale split of another run"
    assert str(tmp_path / "run_001.mcap") not in rec.stats.files
    assert sum(_topics_count(Path(f)) for f in rec.stats.files) == 3


def test_record_refuses_an_output_that_exists(tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    out.write_bytes(b"yesterday's drive")
    r = dexlaunch("record", "-o", str(out), "--connect", f"tcp/127.0.0.1:{free_port()}",
                  "--duration", "1", timeout=60)
    assert r.returncode == 2, r.stderr
    assert "exists already" in r.stderr and str(out) in r.stderr
    assert "Traceback" not in r.stderr
    assert out.read_bytes() == b"yesterday's drive"


def test_record_with_no_session_says_so_and_fails(tmp_path: Path) -> None:
    out = tmp_path / "nothing.mcap"
    ep = f"tcp/127.0.0.1:{free_port()}"  # nobody listens there
    r = dexlaunch("record", "-o", str(out), "--connect", ep, "--duration", "4", timeout=60)
    assert r.returncode == 1, (r.stdout, r.stderr)
    assert "nothing from the session yet" in r.stderr
    assert f"no message of the session was recorded (only this recorder's own status) on {ep}" \
        in r.stderr


@pytest.mark.parametrize("args, code, words", [
    (["--connect", "garbage"], 2, "--connect: endpoint 'garbage' is not of the form"),
    (["--listen", "tcp/127.0.0.1:99999"], 2, "--listen: endpoint"),
])
def test_bad_endpoints_are_an_error_not_a_traceback(tmp_path: Path, args: list[str], code: int,
                                                     words: str) -> None:
    for cmd in (["record", "-o", str(tmp_path / "x.mcap"), "--duration", "1"],
                ["log", "start", "--batch", "b"], ["echo", "dex/vehicle/state"]):
        argv = [*cmd, *args] if cmd[0] != "echo" or args[0] == "--connect" else None
        if argv is None:
            continue  # echo has no --listen
        r = dexlaunch(*argv, timeout=60)
        assert r.returncode == code, (argv, r.stderr)
        assert words in r.stderr, (argv, r.stderr)
        assert "Traceback" not in r.stderr


def test_a_listen_port_in_use_is_an_error_not_a_traceback(tmp_path: Path) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = dexlaunch("record", "-o", str(tmp_path / "x.mcap"), "--listen",
                      f"tcp/127.0.0.1:{port}", "--duration", "1", timeout=60)
    assert r.returncode == 1, r.stderr
    assert "cannot join the bus" in r.stderr and "Address already in use" in r.stderr
    assert "Traceback" not in r.stderr


def test_log_start_that_no_recorder_hears_fails() -> None:
    ep = f"tcp/127.0.0.1:{free_port()}"
    r = dexlaunch("log", "start", "--batch", "nobody", "--connect", ep, "--wait", "1",
                  timeout=60)
    assert r.returncode == 1, (r.stdout, r.stderr)
    assert f"no recorder confirmed within 1 s on {ep}" in r.stderr


def test_standalone_record_does_not_follow_log_start(tmp_path: Path) -> None:
    # `dexlaunch record -o a.mcap` used to obey `log start`: it closed a.mcap and went on in
    # ./logs/<batch>/ of its working folder, while its live line still named a.mcap.
    ep = f"tcp/127.0.0.1:{free_port()}"
    out = tmp_path / "a.mcap"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    rec = subprocess.Popen([*DEX, "record", "-o", str(out), "--listen", ep, "--duration", "6"],
                           cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
    try:
        time.sleep(2.0)
        r = dexlaunch("log", "start", "--batch", "zz", "--connect", ep, "--wait", "1.5",
                      timeout=60)
        assert r.returncode == 1, (r.stdout, r.stderr)  # the only recorder there does not obey
        stdout, stderr = rec.communicate(timeout=60)
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.communicate(timeout=10)
    assert not (tmp_path / "logs").exists()
    assert f"to {out};" in stdout, (stdout, stderr)
    assert stdout.count("recorded ") == 1
    assert LogReader(str(out)).damage is None
    assert "Traceback" not in stderr
