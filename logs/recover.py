"""`dexlaunch log recover`: make a valid file from one a killed recorder left (thesis 5.1).

Every complete chunk is kept: the data section is walked record by record, and at damage (a
chunk whose CRC or compression fails, a record cut off or with a bad length) the walk goes on
at the next whole chunk whose CRC checks, found by scanning forward for the chunk opcode. So a
damaged chunk in the middle loses only itself; a killed recorder's file loses the chunk being
filled (at most `chunk_size_mb`, and at most `flush_s` seconds of data, since a chunk is closed
at least that often). The messages are copied into a fresh file with a new index and summary.
Channels whose definition was in a lost chunk are taken from the input's summary when it can
still be read.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import breakup_chunk

from logs.mcapfile import McapLogWriter
from logs.reader import ChunkRef, LogOpenError, LogReader, _from_summary, same_file, scan


@dataclass
class RecoverResult:
    out: str
    chunks: int  # kept
    messages: int
    damage: str | None  # the first damage, None for a whole file
    lost: list[tuple[int, int, str]] = field(default_factory=list)  # (from byte, to byte, why)
    indexed_chunks: int | None = None  # chunks the input's summary lists, when it has one
    orphans: int = 0  # messages on a channel whose definition was lost

    @property
    def lost_bytes(self) -> int:
        return sum(b - a for a, b, _ in self.lost)


def recover(src: str, out: str, compression: str = "zstd") -> RecoverResult:
    """Copy every complete chunk of `src` into a valid, indexed `out`."""
    if same_file(src, out):
        raise ValueError(f"recover writes a new file; {out} is the damaged input itself")
    with LogReader(src):  # raises LogOpenError for a file that is not MCAP at all
        pass
    size = Path(src).stat().st_size
    with open(src, "rb") as f:
        summary = _from_summary(f)
    schemas: dict[int, Schema] = dict(summary.schemas) if summary else {}
    known: dict[int, Channel] = dict(summary.channels) if summary else {}
    writer = McapLogWriter(out, compression=compression)
    n = 0
    orphans = 0

    def copy(chunk: Chunk, _ref: ChunkRef) -> None:
        nonlocal n, orphans
        for rec in breakup_chunk(chunk):
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                known[rec.id] = rec
            elif isinstance(rec, Message):
                ch = known.get(rec.channel_id)
                if ch is None:
                    orphans += 1
                    continue
                sc = schemas.get(ch.schema_id)
                cid = writer.channel(ch.topic, sc.name if sc else "",
                                     schema_data=sc.data if sc else b"",
                                     message_encoding=ch.message_encoding)
                writer.write(cid, rec.log_time, rec.publish_time, rec.data, rec.sequence)
                n += 1

    try:
        with open(src, "rb") as f:
            contents = scan(f, size, on_chunk=copy, resync=True)
        metadata = contents.metadata or (summary.metadata if summary else [])
        for m in metadata:
            writer.add_metadata(m.name, {**m.metadata, "recovered_from": src})
        writer.close()
    except BaseException:
        writer.abort()  # what was copied stays a valid file
        raise
    return RecoverResult(out, len(contents.chunks), n, contents.damage, contents.lost,
                         len(summary.chunks) if summary else None, orphans)


__all__ = ["LogOpenError", "RecoverResult", "recover"]
