"""`dexlaunch log recover`: make a valid file from one a killed recorder left (thesis 5.1).

Every complete chunk is kept; what was lost is the chunk being filled when the recorder died
(at most `chunk_size_mb`, and at most `flush_s` seconds of data, since a chunk is closed at
least that often). The messages are copied into a fresh file with a new index and summary.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import breakup_chunk

from logs.mcapfile import McapLogWriter
from logs.reader import ChunkRef, LogOpenError, LogReader, scan


@dataclass
class RecoverResult:
    out: str
    chunks: int
    messages: int
    damage: str | None


def recover(src: str, out: str, compression: str = "zstd") -> RecoverResult:
    """Copy every complete chunk of `src` into a valid, indexed `out`."""
    if os.path.abspath(src) == os.path.abspath(out):
        raise ValueError(f"recover writes a new file; {out} is the damaged input itself")
    with LogReader(src):  # raises LogOpenError for a file that is not MCAP at all
        pass
    writer = McapLogWriter(out, compression=compression)
    schemas: dict[int, Schema] = {}
    channels: dict[int, tuple[str, str, bytes]] = {}
    n = 0

    def copy(chunk: Chunk, _ref: ChunkRef) -> None:
        nonlocal n
        for rec in breakup_chunk(chunk):
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                sc = schemas.get(rec.schema_id)
                channels[rec.id] = (rec.topic, sc.name if sc else "", sc.data if sc else b"")
            elif isinstance(rec, Message):
                topic, schema, data = channels[rec.channel_id]
                ch = writer.channel(topic, schema, schema_data=data)
                writer.write(ch, rec.log_time, rec.publish_time, rec.data, rec.sequence)
                n += 1

    size = Path(src).stat().st_size
    with open(src, "rb") as f:
        contents = scan(f, size, on_chunk=copy)
    for m in contents.metadata:
        writer.add_metadata(m.name, {**m.metadata, "recovered_from": src})
    writer.close()
    return RecoverResult(out, len(contents.chunks), n, contents.damage)


__all__ = ["LogOpenError", "RecoverResult", "recover"]
