"""Edges of recover, merge, info and replay: outputs that are inputs, recovered copies beside
their originals, damaged chunks in the middle of indexed and unindexed files, exit codes."""

from __future__ import annotations

import hashlib
import os
import re
import struct
from pathlib import Path

import msgpack
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import breakup_chunk

from logs.reader import ChunkRef, LogReader, _read_chunk
from tests.logs.conftest import dexlaunch, synthetic_log

LINES = "dex/detect/peer/lines"
ENTRY = "tests.logs.sample_modules:Scaler"


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def chunk_refs(path: Path) -> list[ChunkRef]:
    with LogReader(str(path)) as r:
        assert r.indexed and r.damage is None
        return sorted(r.contents.chunks, key=lambda c: c.offset)


def chunk_stamps(path: Path, ref: ChunkRef) -> list[int]:
    """Stamps (publish times) of the LINES messages in one chunk of an intact file."""
    with LogReader(str(path)) as r:
        lines = {i for i, ch in r.contents.channels.items() if ch.topic == LINES}
        return [m.publish_time for m in breakup_chunk(_read_chunk(r._f, ref))
                if isinstance(m, Message) and m.channel_id in lines]


def stamps(path: Path) -> list[int]:
    """LINES stamps of a file, read by the stock MCAP reader with CRC checks."""
    with open(path, "rb") as f:
        return [msgpack.unpackb(m.data)[3]["stamp"]
                for _s, ch, m in make_reader(f, validate_crcs=True).iter_messages()
                if ch.topic == LINES]


def flip(data: bytes, at: int) -> bytes:
    b = bytearray(data)
    b[at] ^= 0xFF
    return bytes(b)


def damage_chunk(data: bytes, ref: ChunkRef) -> bytes:
    """`data` with a byte in the middle of chunk `ref` flipped: a bad CRC there."""
    return flip(data, ref.offset + ref.length // 2)


def data_end(path: Path) -> int:
    """Offset of the data end record: the file cut there has every chunk and no summary."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        assert summary is not None
        last = max(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        return last.chunk_start_offset + last.chunk_length + last.message_index_length


# ---- 1: merge never destroys or re-reads its inputs -------------------------------------------

def test_merge_refuses_an_output_that_is_one_of_the_inputs(tmp_path: Path) -> None:
    batch = tmp_path / "b"
    batch.mkdir()
    synthetic_log(batch / "pc1.mcap", seconds=1, hz=50)
    synthetic_log(batch / "sim.mcap", seconds=1, hz=50)
    before = digest(batch / "sim.mcap")
    for extra in ([], ["--force"]):
        r = dexlaunch("log", "merge", str(batch), "-o", str(batch / "sim.mcap"), *extra)
        assert r.returncode == 2, r.stderr
        assert "sim.mcap" in r.stderr and "one of the batch" in r.stderr
        assert "Traceback" not in r.stderr
        assert digest(batch / "sim.mcap") == before
    # the same file by another path is the same file
    r = dexlaunch("log", "merge", str(batch), "-o", str(batch / ".." / "b" / "pc1.mcap"))
    assert r.returncode == 2 and "one of the batch" in r.stderr, r.stderr


def test_merge_output_inside_the_batch_is_not_read_and_not_overwritten_unforced(
        tmp_path: Path) -> None:
    batch = tmp_path / "b"
    batch.mkdir()
    synthetic_log(batch / "pc1.mcap", seconds=1, hz=50)
    synthetic_log(batch / "pc2.mcap", seconds=1, hz=50)
    with LogReader(str(batch / "pc1.mcap")) as rd:
        per_file = sum(1 for _ in rd.messages())
    out = batch / "all.mcap"
    first = dexlaunch("log", "merge", str(batch), "-o", str(out))
    assert first.returncode == 0, first.stderr
    assert f"merged {2 * per_file} messages from 2 files" in first.stdout
    made = digest(out)
    again = dexlaunch("log", "merge", str(batch), "-o", str(out))
    assert again.returncode == 2 and "exists" in again.stderr and "--force" in again.stderr
    assert digest(out) == made
    forced = dexlaunch("log", "merge", str(batch), "-o", str(out), "--force")
    assert forced.returncode == 0, forced.stderr
    assert f"merged {2 * per_file} messages from 2 files" in forced.stdout  # not its own output
    assert "left out of the inputs" in forced.stderr
    with LogReader(str(out)) as rd:
        assert sum(1 for _ in rd.messages()) == 2 * per_file
    # an existing file outside the batch: the same rule
    other = tmp_path / "other.mcap"
    other.write_bytes(b"keep me")
    r = dexlaunch("log", "merge", str(batch), "-o", str(other))
    assert r.returncode == 2 and "other.mcap" in r.stderr and other.read_bytes() == b"keep me"
    help_text = dexlaunch("log", "merge", "--help").stdout
    assert "--force" in help_text


# ---- 3: a recovered copy replaces its original in a merge -------------------------------------

def test_merge_uses_the_recovered_copy_not_both(tmp_path: Path) -> None:
    batch = tmp_path / "b"
    batch.mkdir()
    good = synthetic_log(tmp_path / "good.mcap", seconds=2, hz=50, chunk_bytes=4096)
    (batch / "pc1.mcap").write_bytes(good.read_bytes()[: data_end(good)])  # killed: no summary
    synthetic_log(batch / "pc2.mcap", seconds=1, hz=50)
    rec = dexlaunch("log", "recover", str(batch / "pc1.mcap"))
    assert rec.returncode == 0, rec.stderr
    assert (batch / "pc1.recovered.mcap").is_file()
    total = 0
    for name in ("pc1.recovered.mcap", "pc2.mcap"):
        with LogReader(str(batch / name)) as rd:
            total += sum(1 for _ in rd.messages())
    out = tmp_path / "all.mcap"
    m = dexlaunch("log", "merge", str(batch), "-o", str(out))
    assert m.returncode == 0, m.stderr
    assert "pc1.recovered.mcap" in m.stderr and "recovered copy" in m.stderr
    assert f"merged {total} messages from 2 files" in m.stdout
    with LogReader(str(out)) as rd:
        pubs = [(x.topic, x.publish_time) for x in rd.messages()]
    assert len(pubs) == total


# ---- 4: recover keeps every chunk that decodes -------------------------------------------------

def test_recover_skips_a_damaged_middle_chunk_of_an_indexed_file(tmp_path: Path) -> None:
    good = synthetic_log(tmp_path / "good.mcap", seconds=8, hz=50, chunk_bytes=4096)
    refs = chunk_refs(good)
    assert len(refs) > 10
    data = good.read_bytes()
    want = stamps(good)
    for k in (0, len(refs) // 3):  # the first chunk defines the channels: the summary has them
        bad = refs[k]
        lost = chunk_stamps(good, bad)
        assert lost
        src = tmp_path / f"bad{k}.mcap"
        src.write_bytes(damage_chunk(data, bad))
        out = tmp_path / f"fixed{k}.mcap"
        r = dexlaunch("log", "recover", str(src), "-o", str(out))
        assert r.returncode == 0, r.stderr
        assert stamps(out) == [s for s in want if s not in set(lost)]
        assert f"in {len(refs) - 1} complete chunks of the {len(refs)} in its index" in r.stdout
        m = re.search(r"lost bytes (\d+)-(\d+)", r.stdout)
        assert m and int(m.group(1)) == bad.offset and int(m.group(2)) >= bad.offset + bad.length
        with open(out, "rb") as f:
            assert make_reader(f).get_summary().statistics.chunk_count > 0


def test_recover_without_a_summary_scans_on_to_the_next_chunk(tmp_path: Path) -> None:
    good = synthetic_log(tmp_path / "good.mcap", seconds=8, hz=50, chunk_bytes=4096)
    refs = chunk_refs(good)
    data = good.read_bytes()[: data_end(good)]  # no summary: nothing points at the chunks
    want = stamps(good)
    a, b = refs[len(refs) // 4], refs[len(refs) // 2]
    damaged = damage_chunk(data, a)  # a bad CRC
    damaged = damaged[: b.offset + 1] + struct.pack("<Q", 2**40) + damaged[b.offset + 9:]  # a bad length
    src = tmp_path / "killed.mcap"
    src.write_bytes(damaged)
    out = tmp_path / "fixed.mcap"
    r = dexlaunch("log", "recover", str(src), "-o", str(out))
    assert r.returncode == 0, r.stderr
    lost = set(chunk_stamps(good, a)) | set(chunk_stamps(good, b))
    assert stamps(out) == [s for s in want if s not in lost]
    ranges = [(int(x), int(y)) for x, y in re.findall(r"lost bytes (\d+)-(\d+)", r.stdout)]
    assert [x for x, _ in ranges] == [a.offset, b.offset]
    assert f"in {len(refs) - 2} complete chunks into" in r.stdout


# ---- 6: exit codes for damaged input -----------------------------------------------------------

def test_log_info_checks_chunk_crcs(tmp_path: Path) -> None:
    good = synthetic_log(tmp_path / "good.mcap", seconds=4, hz=50, chunk_bytes=4096)
    refs = chunk_refs(good)
    data = good.read_bytes()
    bad = refs[len(refs) // 2]
    flipped = tmp_path / "flipped.mcap"
    flipped.write_bytes(damage_chunk(data, bad))
    r = dexlaunch("log", "info", str(flipped))
    assert r.returncode == 1, r.stderr
    assert f"flipped.mcap: damaged chunk at byte {bad.offset}" in r.stderr
    assert "Traceback" not in r.stderr
    trusting = dexlaunch("log", "info", "--no-check", str(flipped))
    assert trusting.returncode == 0 and "--no-check" in dexlaunch("log", "info", "--help").stdout
    assert dexlaunch("log", "info", str(good)).returncode == 0


def test_log_info_of_a_file_cut_inside_its_summary_warns_and_exits_1(tmp_path: Path) -> None:
    good = synthetic_log(tmp_path / "good.mcap", seconds=4, hz=50, chunk_bytes=4096)
    data = good.read_bytes()
    cut = tmp_path / "cut_summary.mcap"
    cut.write_bytes(data[: len(data) - 40])  # inside the summary: every chunk is there
    c = dexlaunch("log", "info", str(cut))
    assert c.returncode == 1, c.stderr
    assert "no index" in c.stdout and "cut_summary.mcap" in c.stderr and "byte" in c.stderr


def test_merge_skips_a_file_that_is_not_mcap(tmp_path: Path) -> None:
    batch = tmp_path / "b"
    batch.mkdir()
    synthetic_log(batch / "pc1.mcap", seconds=1, hz=50)
    (batch / "junk.mcap").write_bytes(os.urandom(3000))
    with LogReader(str(batch / "pc1.mcap")) as rd:
        n = sum(1 for _ in rd.messages())
    out = tmp_path / "all.mcap"
    r = dexlaunch("log", "merge", str(batch), "-o", str(out))
    assert r.returncode == 1, r.stderr
    assert "junk.mcap" in r.stderr and "not an MCAP file" in r.stderr and "Traceback" not in r.stderr
    assert f"merged {n} messages from 1 files" in r.stdout
    with LogReader(str(out)) as rd:
        assert sum(1 for _ in rd.messages()) == n


def summary_count(path: Path) -> int:
    with LogReader(str(path)) as rd:
        return sum(1 for m in rd.messages() if m.topic == "dex/detect/summary/lines")


def test_replay_of_damaged_input_stops_there_and_exits_1(tmp_path: Path) -> None:
    good = synthetic_log(tmp_path / "good.mcap", seconds=6, hz=50, chunk_bytes=4096)
    refs = chunk_refs(good)
    data = good.read_bytes()
    bad = refs[len(refs) // 3]
    flipped = tmp_path / "flipped.mcap"
    flipped.write_bytes(damage_chunk(data, bad))
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: bad.offset + bad.length // 2])
    outs = {}
    for src in (good, flipped, cut):
        out = tmp_path / f"{src.stem}.out.mcap"
        r = dexlaunch("replay", ENTRY, str(src), "-o", str(out))
        assert r.returncode == (0 if src is good else 1), r.stderr
        if src is not good:
            assert f"{src.name}: " in r.stderr and f"byte {bad.offset}" in r.stderr
        outs[src.stem] = summary_count(out)
    # steps (10 Hz) stop at the damage: the flipped file's index reaches to the end, but its
    # outputs end where the cut file's do
    assert outs["flipped"] == outs["cut"] < outs["good"] // 2
    with LogReader(str(tmp_path / "flipped.out.mcap")) as rd:
        assert rd.end_time < bad.start


def test_replay_refuses_to_write_over_its_input_or_reference(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "in.mcap", seconds=1, hz=50)
    ref = synthetic_log(tmp_path / "ref.mcap", seconds=1, hz=50)
    before = digest(log)
    r = dexlaunch("replay", ENTRY, str(log), "-o", str(log), "--compare")
    assert r.returncode == 2 and "in.mcap" in r.stderr and "outputs match" not in r.stdout
    assert digest(log) == before
    r = dexlaunch("replay", ENTRY, str(log), "-o", str(tmp_path / "." / "ref.mcap"),
                  "--compare", str(ref))
    assert r.returncode == 2 and "ref.mcap" in r.stderr and "reference" in r.stderr


def test_replay_compare_with_a_damaged_reference_warns_and_exits_1(tmp_path: Path) -> None:
    log = synthetic_log(tmp_path / "in.mcap", seconds=4, hz=50, chunk_bytes=4096)
    ref = tmp_path / "ref.mcap"
    r = dexlaunch("replay", ENTRY, str(log), "-o", str(ref))
    assert r.returncode == 0, r.stderr
    same = dexlaunch("replay", ENTRY, str(log), "--compare", str(ref))
    assert same.returncode == 0 and "outputs match" in same.stdout, same.stdout + same.stderr
    refs = chunk_refs(ref)
    bad = refs[len(refs) // 2]
    ref.write_bytes(damage_chunk(ref.read_bytes(), bad))
    dmg = dexlaunch("replay", ENTRY, str(log), "--compare", str(ref))
    assert dmg.returncode == 1, dmg.stdout + dmg.stderr
    assert f"ref.mcap: damaged chunk at byte {bad.offset}" in dmg.stderr
