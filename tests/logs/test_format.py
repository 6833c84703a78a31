"""Log files: self-contained payloads, stock MCAP readability, index seeks, metadata."""

from __future__ import annotations

import json
from pathlib import Path

import msgpack
import numpy as np
from mcap.reader import NonSeekingReader, make_reader

from logs.mcapfile import McapLogWriter
from logs.meta import file_metadata
from logs.payload import from_sample, split
from logs.reader import LogReader
from logs.select import TopicFilter, glob_match
from tests.logs.conftest import T0, line_report, synthetic_log
from topics import codec
from topics.messages import CameraFrame


def frame(i: int) -> CameraFrame:
    data = np.random.default_rng(i).integers(0, 256, (480, 640, 2), dtype=np.uint8)
    return CameraFrame(stamp=T0 + i, camera_id="fc", encoding="yuyv", width=640, height=480,
                       sequence=i, data=data)


def test_frame_sample_repacks_to_the_plain_codec_form_and_back() -> None:
    msg = frame(3)
    header, oob = codec.encode_split(msg)
    pixels = b"".join(bytes(b) for b in oob)
    data, schema, stamp = from_sample(pixels, header)
    assert data == codec.encode(msg)  # what a stock msgpack reader can decode
    assert (schema, stamp) == ("dex.CameraFrame", T0 + 3)
    payload, attachment = split(data)
    assert attachment == header and payload == pixels  # as a camera puts it on the bus
    back = codec.decode(CameraFrame, attachment, payload)
    assert np.array_equal(back.data, msg.data)


def test_small_message_is_stored_as_sent() -> None:
    raw = codec.encode(line_report(7))
    assert from_sample(raw, None) == (raw, "dex.LineReport", 7)
    assert split(raw) == (raw, None)


def test_stock_reader_opens_file_with_schemas_metadata_and_msgpack(tmp_path: Path) -> None:
    path = tmp_path / "a.mcap"
    w = McapLogWriter(str(path), compression="lz4", chunk_bytes=200_000)
    w.add_metadata("dexter", file_metadata("pcA", "b1"))
    for i in range(12):
        ch = w.channel("dex/camera/fc/frame", "dex.CameraFrame",
                       schema_data=json.dumps(CameraFrame.model_json_schema()).encode())
        w.write(ch, T0 + i * 66_000_000, T0 + i, codec.encode(frame(i)))
    w.close()
    with open(path, "rb") as f:
        r = make_reader(f, validate_crcs=True)
        summary = r.get_summary()
        assert summary.statistics.message_count == 12 and len(summary.chunk_indexes) >= 6
        meta = {m.name: m.metadata for m in r.iter_metadata()}
        assert meta["dexter"]["computer"] == "pcA" and meta["dexter"]["git_revision"]
        for schema, channel, m in r.iter_messages():
            assert channel.message_encoding == "msgpack" and schema.encoding == "jsonschema"
            assert json.loads(schema.data)["title"] == "CameraFrame"
            body = msgpack.unpackb(m.data)[3]  # plain msgpack, no code of ours
            assert body["stamp"] == m.publish_time and len(body["data"]["data"]) == 480 * 640 * 2
    with open(path, "rb") as f:  # the linear reader checks chunk CRCs and the record layout
        assert sum(1 for _ in NonSeekingReader(f, validate_crcs=True).iter_messages()) == 12


def test_seek_reads_only_the_chunks_at_the_wanted_time(tmp_path: Path) -> None:
    path = synthetic_log(tmp_path / "s.mcap", seconds=20, hz=50, chunk_bytes=4096)
    with LogReader(str(path)) as r:
        n_chunks = len(r.contents.chunks)
        assert n_chunks > 50
        target = T0 + 15 * 10**9
        first = next(r.messages(start=target))
        assert first.log_time == target and first.topic == "dex/detect/peer/lines"
        assert r.chunks_read <= 2, f"a seek read {r.chunks_read} of {n_chunks} chunks"
        times = [m.log_time for m in r.messages(start=target, end=target + 10**9)]
        assert times == sorted(times) and len(times) == 50 + 10


def test_topic_globs_follow_key_expressions() -> None:
    assert glob_match("dex/camera/*/frame", "dex/camera/front/frame")
    assert not glob_match("dex/camera/*/frame", "dex/camera/a/b/frame")
    assert glob_match("dex/**", "dex/a/b/c") and glob_match("dex/detect/rake*/lines",
                                                           "dex/detect/rake_edge/lines")
    keep = TopicFilter(["dex/detect/**", "dex/camera/*/frame"], ["dex/detect/summary/*"])
    assert keep("dex/detect/x/lines") and keep("dex/camera/fc/frame")
    assert not keep("dex/detect/summary/lines") and not keep("dex/vehicle/state")
