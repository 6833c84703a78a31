"""Reading logs: by the MCAP index when the file has one, else by a scan up to the damage.

Seeking never reads the file from the start: the summary's chunk index says which chunks hold
messages at or after the wanted time, and only those are read (thesis 5.1, "scroll bar").
A file without a summary (a recorder killed with SIGKILL) or with a damaged chunk is read up
to the damage; `damage` then says where and why, for the caller to print.
"""

from __future__ import annotations

import heapq
import io
import os
import struct
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import MAGIC_SIZE, breakup_chunk

from logs.mcapfile import MAGIC

#: What a damaged file raises while being read: bad lengths, bad compression, bad CRCs.
READ_ERRORS = (McapError, ValueError, EOFError, struct.error, OSError, KeyError, IndexError,
               MemoryError, OverflowError, RuntimeError, UnicodeDecodeError,
               zstandard.ZstdError)


@dataclass(frozen=True)
class Record:
    topic: str
    schema: str
    log_time: int
    publish_time: int
    data: bytes


@dataclass(frozen=True)
class ChunkRef:
    start: int  # message_start_time
    end: int
    offset: int  # of the chunk record
    length: int
    topics: frozenset[int] = frozenset()  # channel ids, when the index says


@dataclass
class Contents:
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    chunks: list[ChunkRef] = field(default_factory=list)
    metadata: list[Metadata] = field(default_factory=list)
    counts: dict[int, int] | None = None  # per channel, from the statistics
    message_count: int | None = None
    indexed: bool = False
    damage: str | None = None


class LogOpenError(Exception):
    """A file that is not an MCAP log at all; the message names it."""


def _read_chunk(f: io.BufferedReader, ref: ChunkRef) -> Chunk:
    f.seek(ref.offset)
    opcode, length = struct.unpack("<BQ", f.read(9))
    if opcode != Opcode.CHUNK or length != ref.length - 9:
        raise McapError(f"no chunk record at byte {ref.offset}")
    return Chunk.read(ReadDataStream(f))


def _check_times(records: list, ref: ChunkRef) -> None:
    """The CRC covers a chunk's records, not its header: a damaged start/end time would break
    the time order, so a chunk whose messages lie outside its own time range is damaged."""
    for rec in records:
        if isinstance(rec, Message) and not ref.start <= rec.log_time <= ref.end:
            raise McapError(f"message at {rec.log_time} outside the chunk's time range "
                            f"[{ref.start}, {ref.end}]")


def _from_summary(f: io.BufferedReader) -> Contents | None:
    try:
        f.seek(0)
        summary = SeekingReader(f).get_summary()
    except READ_ERRORS:
        return None
    if summary is None or (not summary.chunk_indexes and summary.statistics is None):
        return None
    c = Contents(schemas=dict(summary.schemas), channels=dict(summary.channels), indexed=True)
    for ci in summary.chunk_indexes:
        c.chunks.append(ChunkRef(ci.message_start_time, ci.message_end_time,
                                 ci.chunk_start_offset, ci.chunk_length,
                                 frozenset(ci.message_index_offsets)))
    if summary.statistics is not None:
        c.counts = dict(summary.statistics.channel_message_counts)
        c.message_count = summary.statistics.message_count
    for mi in summary.metadata_indexes:
        f.seek(mi.offset + 9)
        c.metadata.append(Metadata.read(ReadDataStream(f)))
    return c


def scan(f: io.BufferedReader, size: int, on_chunk: Callable[[Chunk, ChunkRef], None] | None = None
         ) -> Contents:
    """Walk the data section record by record, keeping every complete chunk; stop at damage."""
    c = Contents()
    f.seek(MAGIC_SIZE)
    pos = MAGIC_SIZE
    while True:
        head = f.read(9)
        if len(head) == 0:
            c.damage = f"ends at byte {pos} without a summary (not closed: recorder killed?)"
            return c
        if len(head) < 9:
            c.damage = f"cut off inside a record header at byte {pos}"
            return c
        opcode, length = struct.unpack("<BQ", head)
        if pos + 9 + length > size:
            c.damage = f"cut off inside a record at byte {pos} ({size - pos} of {9 + length} bytes)"
            return c
        if opcode in (Opcode.DATA_END, Opcode.FOOTER):
            return c
        body = f.read(length)
        try:
            stream = ReadDataStream(io.BytesIO(body))
            if opcode == Opcode.CHUNK:
                chunk = Chunk.read(stream)
                ref = ChunkRef(chunk.message_start_time, chunk.message_end_time, pos, 9 + length)
                for rec in breakup_chunk(chunk, validate_crc=True):  # catches a damaged chunk
                    if isinstance(rec, Schema):
                        c.schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        c.channels[rec.id] = rec
                c.chunks.append(ref)
                if on_chunk is not None:
                    on_chunk(chunk, ref)
            elif opcode == Opcode.SCHEMA:
                rec = Schema.read(stream)
                c.schemas[rec.id] = rec
            elif opcode == Opcode.CHANNEL:
                rec = Channel.read(stream)
                c.channels[rec.id] = rec
            elif opcode == Opcode.METADATA:
                c.metadata.append(Metadata.read(stream))
        except READ_ERRORS as exc:
            c.damage = f"damaged record at byte {pos}: {exc}"
            return c
        pos += 9 + length


class LogReader:
    """One log file. `damage` is None for an intact file."""

    def __init__(self, path: str) -> None:
        self.path = path
        try:
            self._f = open(path, "rb")  # noqa: SIM115 - kept open for seeking; close() closes it
        except OSError as exc:
            raise LogOpenError(f"{path}: {exc.strerror}") from exc
        self.size = os.fstat(self._f.fileno()).st_size
        if self._f.read(MAGIC_SIZE) != MAGIC:
            self._f.close()
            raise LogOpenError(f"{path}: not an MCAP file (bad magic at byte 0)")
        c = _from_summary(self._f)
        if c is None:
            c = scan(self._f, self.size)
        self.contents = c
        self.damage = c.damage
        self.chunks_read = 0  # chunks decompressed by messages(): what a seek cost

    @property
    def indexed(self) -> bool:
        return self.contents.indexed

    @property
    def start_time(self) -> int:
        return min((r.start for r in self.contents.chunks), default=0)

    @property
    def end_time(self) -> int:
        return max((r.end for r in self.contents.chunks), default=0)

    def metadata(self) -> dict[str, str]:
        out: dict[str, str] = {}
        for m in self.contents.metadata:
            if m.name == "dexter":
                out.update(m.metadata)
        return out

    def topics(self) -> dict[str, str]:
        """topic -> schema name."""
        out = {}
        for ch in self.contents.channels.values():
            sc = self.contents.schemas.get(ch.schema_id)
            out[ch.topic] = sc.name if sc else ""
        return out

    def messages(self, start: int | None = None, end: int | None = None,
                 keep: Callable[[str], bool] | None = None) -> Iterator[Record]:
        """Messages with start <= log_time < end, in log-time order, reading only the chunks
        that can hold them. Stops at a damaged chunk and sets `damage`."""
        chans = self.contents.channels
        wanted = None if keep is None else {i for i, ch in chans.items() if keep(ch.topic)}
        refs = [r for r in self.contents.chunks
                if (start is None or r.end >= start) and (end is None or r.start < end)
                and (wanted is None or not r.topics or r.topics & wanted)]
        refs.sort(key=lambda r: (r.start, r.offset))
        heap: list[tuple[int, int, Record]] = []
        seq = 0
        i = 0
        while i < len(refs) or heap:
            while i < len(refs) and (not heap or refs[i].start <= heap[0][0]):
                self.chunks_read += 1
                try:
                    records = breakup_chunk(_read_chunk(self._f, refs[i]), validate_crc=True)
                    _check_times(records, refs[i])
                except READ_ERRORS as exc:
                    self.damage = f"damaged chunk at byte {refs[i].offset}: {exc}"
                    refs = refs[:i]
                    break
                for rec in records:
                    if not isinstance(rec, Message):
                        if isinstance(rec, Channel) and rec.id not in chans:
                            chans[rec.id] = rec
                        continue
                    if (start is not None and rec.log_time < start) or (
                            end is not None and rec.log_time >= end):
                        continue
                    if wanted is not None and rec.channel_id not in wanted:
                        continue
                    ch = chans[rec.channel_id]
                    sc = self.contents.schemas.get(ch.schema_id)
                    heapq.heappush(heap, (rec.log_time, seq, Record(
                        ch.topic, sc.name if sc else "", rec.log_time, rec.publish_time,
                        rec.data)))
                    seq += 1
                i += 1
            if heap:
                yield heapq.heappop(heap)[2]

    def close(self) -> None:
        self._f.close()

    def __enter__(self) -> LogReader:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def merged(readers: Iterable[LogReader], start: int | None = None, end: int | None = None,
           keep: Callable[[str], bool] | None = None) -> Iterator[Record]:
    """The messages of several files (one batch) in one log-time order."""
    its = [r.messages(start, end, keep) for r in readers]
    return heapq.merge(*its, key=lambda rec: rec.log_time)
