"""Faults: a recorder killed with SIGKILL, a file that cannot grow, damaged inputs."""

from __future__ import annotations

import os
import resource
import signal
import time
from pathlib import Path

import msgpack
from mcap.reader import NonSeekingReader, make_reader

from logs.reader import LogReader
from tests.conftest import wait_until
from tests.logs.conftest import DEX, Statuses, dexlaunch, synthetic_log

LINES = "dex/detect/peer/lines"
FRAMES = "dex/camera/test/frame"


def stamps(path: Path, topic: str) -> list[int]:
    with open(path, "rb") as f:
        return [msgpack.unpackb(m.data)[3]["stamp"]
                for _s, ch, m in make_reader(f, validate_crcs=True).iter_messages()
                if ch.topic == topic]


def start_recording(hub, publishers, procs, out: Path, *extra: str, **kw):
    bus, ep = hub
    statuses = Statuses(bus, "record-")
    rec = procs([*DEX, "record", "-o", str(out), "--connect", ep, *extra], **kw)
    assert wait_until(lambda: len(statuses) >= 1, 20), "the recorder never reported"
    return rec, ep


def test_sigkill_then_recover_keeps_every_complete_chunk(hub, publishers, procs,
                                                         tmp_path: Path) -> None:
    out = tmp_path / "killed.mcap"
    rec, ep = start_recording(hub, publishers, procs, out, "--chunk-size", "0.05")
    pub = publishers("lines", ep, 300, 200.0)
    pub.expect("ready")
    time.sleep(0.5)
    pub.send("go")
    pub.expect("done")
    time.sleep(1.6)  # a chunk is closed at least once a second: all of it is on disk now
    os.kill(rec.proc.pid, signal.SIGKILL)
    rec.proc.wait(10)

    info = dexlaunch("log", "info", str(out))
    assert info.returncode == 1 and "without a summary" in info.stderr
    assert "Traceback" not in info.stderr
    fixed = tmp_path / "fixed.mcap"
    r = dexlaunch("log", "recover", str(out), "-o", str(fixed))
    assert r.returncode == 0, r.stderr
    assert stamps(fixed, LINES) == list(range(1, 301))
    with open(fixed, "rb") as f:
        assert make_reader(f).get_summary().statistics.message_count >= 300


def test_sigkill_while_writing_loses_at_most_the_open_chunk(hub, publishers, procs,
                                                            tmp_path: Path) -> None:
    out = tmp_path / "killed.mcap"
    rec, ep = start_recording(hub, publishers, procs, out, "--chunk-size", "1")
    pub = publishers("frames", ep, 1000, 30.0)
    pub.expect("ready")
    time.sleep(0.5)
    pub.send("go")
    assert wait_until(lambda: out.stat().st_size > 5_000_000, 20)
    os.kill(rec.proc.pid, signal.SIGKILL)  # while frames keep coming
    rec.proc.wait(10)
    size = out.stat().st_size
    fixed = tmp_path / "fixed.mcap"
    r = dexlaunch("log", "recover", str(out), "-o", str(fixed))
    assert r.returncode == 0, r.stderr
    got = stamps(fixed, FRAMES)
    assert got == list(range(1, len(got) + 1))  # from the first frame on, no hole
    # what is lost is the open chunk: at most 1 MB of the file's frames (two 600 KB frames)
    assert len(got) * 614_400 >= size - 2 * 1024 * 1024 - 2 * 614_400


def _limit_file_size() -> None:
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # get EFBIG instead of being killed
    resource.setrlimit(resource.RLIMIT_FSIZE, (3_000_000, 3_000_000))


def test_file_size_limit_stops_cleanly_with_a_valid_file(hub, publishers, procs,
                                                         tmp_path: Path) -> None:
    out = tmp_path / "full.mcap"
    rec, ep = start_recording(hub, publishers, procs, out, "--chunk-size", "0.5",
                              "--compression", "none", preexec_fn=_limit_file_size)
    pub = publishers("frames", ep, 40, 30.0)
    pub.expect("ready")
    time.sleep(0.5)
    pub.send("go")
    code, _out, err = rec.finish(30)
    assert code == 1
    assert "File too large" in err and str(out) in err and "Traceback" not in err
    assert out.stat().st_size <= 3_000_000
    with open(out, "rb") as f:  # the summary is there: a stock reader opens it
        summary = make_reader(f, validate_crcs=True).get_summary()
        assert summary is not None and summary.statistics.message_count >= 2
    with open(out, "rb") as f:
        assert sum(1 for _ in NonSeekingReader(f, validate_crcs=True).iter_messages()) >= 2


def test_unwritable_output_is_a_clear_error(hub, tmp_path: Path) -> None:
    _bus, ep = hub
    (tmp_path / "file").write_text("")  # a folder that is a file: fails even for root
    r = dexlaunch("record", "-o", str(tmp_path / "file" / "a.mcap"), "--connect", ep,
                  "--duration", "5")
    assert r.returncode == 1 and "a.mcap" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_truncated_and_corrupt_files_are_read_up_to_the_damage(tmp_path: Path) -> None:
    good = synthetic_log(tmp_path / "good.mcap", seconds=4, hz=50, chunk_bytes=4096)
    data = good.read_bytes()
    with LogReader(str(good)) as r:
        chunks = r.contents.chunks
        total = sum(1 for m in r.messages() if m.topic == LINES)
    cut = tmp_path / "cut.mcap"
    mid = chunks[len(chunks) // 2]
    cut.write_bytes(data[: mid.offset + mid.length // 2])
    flipped = tmp_path / "flipped.mcap"
    b = bytearray(data)
    b[mid.offset + mid.length // 2] ^= 0xFF
    flipped.write_bytes(bytes(b))
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(os.urandom(5000))
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")

    info = dexlaunch("log", "info", str(cut))
    assert info.returncode == 1 and "cut off inside a record" in info.stderr
    n = int(next(ln for ln in info.stdout.splitlines() if LINES in ln).split()[1])
    assert 0 < n < total
    for path, word in ((cut, "cut off"), (flipped, "damaged chunk")):
        p = dexlaunch("play", str(path), "--listen", "tcp/127.0.0.1:0", "--rate", "16",
                      "--delay", "0")
        assert p.returncode == 1 and word in p.stderr, p.stderr
        assert "Traceback" not in p.stderr
        sent = int(p.stdout.strip().splitlines()[-1].split()[1])
        assert 0 < sent < total * 1.2
    for path in (garbage, empty):
        for cmd in (["log", "info"], ["play"], ["log", "recover"]):
            r = dexlaunch(*cmd, str(path))
            assert r.returncode == 2 and "not an MCAP file" in r.stderr, (cmd, r.stderr)
            assert "Traceback" not in r.stderr
    fixed = tmp_path / "fixed.mcap"
    assert dexlaunch("log", "recover", str(cut), "-o", str(fixed)).returncode == 0
    assert 0 < len(stamps(fixed, LINES)) < total
