"""Reading logs: by the MCAP index when the file has one, else by a scan up to the damage.

Seeking never reads the file from the start: the summary's chunk index says which chunks hold
messages at or after the wanted time, and only those are read (thesis 5.1, "scroll bar").
A file without a summary (a recorder killed with SIGKILL) or with a damaged chunk is read up
to the damage; `damage` then says where and why, for the caller to print.
"""

from __future__ import annotations

import heapq
import io
import mmap
import os
import struct
import zlib
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import lz4.frame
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
    #: (first byte, end byte, reason) of every damaged stretch a resyncing scan skipped
    lost: list[tuple[int, int, str]] = field(default_factory=list)
    summary_error: str | None = None  # why the summary could not be read, if there is one
    data_end: int = 0  # where the scan stopped: the data end record, or the damage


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


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """Whether two paths name the same file (symlinks, `..`, hard links), existing or not."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def _chunk_payload(chunk: Chunk) -> bytes:
    if chunk.compression == "zstd":
        return zstandard.ZstdDecompressor().decompress(
            chunk.data, max_output_size=chunk.uncompressed_size)
    if chunk.compression == "lz4":
        return lz4.frame.decompress(chunk.data)
    if chunk.compression == "":
        return chunk.data
    raise McapError(f"unknown chunk compression {chunk.compression!r}")


def check_chunk(chunk: Chunk) -> None:
    """Raise if the chunk does not decompress to its size and CRC (a CRC of 0 means none was
    written: then its records must parse)."""
    raw = _chunk_payload(chunk)
    if len(raw) != chunk.uncompressed_size:
        raise McapError(f"chunk decompresses to {len(raw)} bytes, not {chunk.uncompressed_size}")
    if chunk.uncompressed_crc == 0:
        breakup_chunk(chunk)
    elif zlib.crc32(raw) != chunk.uncompressed_crc:
        raise McapError(f"chunk CRC mismatch (expected {chunk.uncompressed_crc}, "
                        f"calculated {zlib.crc32(raw)})")


_CHUNK_FIXED = 8 * 3 + 4 + 4 + 8  # start, end, uncompressed size, crc, compression length, data length


def _chunk_at(buf: mmap.mmap, size: int, p: int) -> tuple[Chunk, list] | None:
    """The chunk record at byte `p`, if there is a whole one there whose CRC checks."""
    if p + 9 + _CHUNK_FIXED > size or buf[p] != Opcode.CHUNK:
        return None
    (length,) = struct.unpack_from("<Q", buf, p + 1)
    (clen,) = struct.unpack_from("<I", buf, p + 9 + 28)
    if length < _CHUNK_FIXED or p + 9 + length > size or clen > 8:
        return None
    if bytes(buf[p + 41:p + 41 + clen]) not in (b"", b"zstd", b"lz4"):
        return None
    (dlen,) = struct.unpack_from("<Q", buf, p + 41 + clen)
    if dlen != length - _CHUNK_FIXED - clen:
        return None
    try:
        chunk = Chunk.read(ReadDataStream(io.BytesIO(buf[p + 9:p + 9 + length])))
        check_chunk(chunk)
        records = breakup_chunk(chunk)
        _check_times(records, ChunkRef(chunk.message_start_time, chunk.message_end_time, p,
                                       9 + length))
    except READ_ERRORS:
        return None
    return chunk, records


def next_chunk(f: io.BufferedReader, size: int, start: int) -> int | None:
    """Offset of the first whole, CRC-valid chunk record at or after `start`: a scan for the
    chunk opcode, each hit checked (lengths add up, known compression, CRC)."""
    if start >= size:
        return None
    with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as buf:
        p = buf.find(bytes([Opcode.CHUNK]), start)
        while p != -1:
            if _chunk_at(buf, size, p) is not None:
                return p
            p = buf.find(bytes([Opcode.CHUNK]), p + 1)
    return None


def _from_summary(f: io.BufferedReader, errors: list[str] | None = None) -> Contents | None:
    """The contents by the summary; None if there is none (or it has no index), with the
    reason appended to `errors` when the summary is there but cannot be read."""
    try:
        f.seek(0)
        summary = SeekingReader(f).get_summary()
    except READ_ERRORS as exc:
        if errors is not None:
            errors.append(f"{type(exc).__name__}: {exc}")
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


def scan(f: io.BufferedReader, size: int, on_chunk: Callable[[Chunk, ChunkRef], None] | None = None,
         resync: bool = False) -> Contents:
    """Walk the data section record by record, keeping every complete chunk; stop at damage.
    With `resync`, go on after damage at the next whole chunk whose CRC checks (found by its
    opcode), and list each skipped stretch in `lost`; `damage` says the first."""
    c = Contents()
    pos = MAGIC_SIZE
    while True:
        problem, nxt = _scan_record(f, size, pos, c, on_chunk)
        if problem is None and nxt is None:  # data end, footer, or the end of the file
            c.data_end = pos
            return c
        if problem is None:
            pos = nxt
            continue
        if c.damage is None:
            c.damage = problem
        found = next_chunk(f, size, pos + 1) if resync else None
        if resync and pos < size:
            c.lost.append((pos, size if found is None else found, problem))
        if found is None:
            c.data_end = pos
            return c
        pos = found


def _scan_record(f: io.BufferedReader, size: int, pos: int, c: Contents,
                 on_chunk: Callable[[Chunk, ChunkRef], None] | None
                 ) -> tuple[str | None, int | None]:
    """(damage, None), (None, next position), or (None, None) at the end of the data."""
    f.seek(pos)
    head = f.read(9)
    if len(head) == 0:
        return f"ends at byte {pos} without a summary (not closed: recorder killed?)", None
    if len(head) < 9:
        return f"cut off inside a record header at byte {pos}", None
    opcode, length = struct.unpack("<BQ", head)
    if pos + 9 + length > size:
        return f"cut off inside a record at byte {pos} ({size - pos} of {9 + length} bytes)", None
    if opcode in (Opcode.DATA_END, Opcode.FOOTER):
        return None, None
    body = f.read(length)
    try:
        stream = ReadDataStream(io.BytesIO(body))
        if opcode == Opcode.CHUNK:
            chunk = Chunk.read(stream)
            ref = ChunkRef(chunk.message_start_time, chunk.message_end_time, pos, 9 + length)
            records = breakup_chunk(chunk, validate_crc=True)  # catches a damaged chunk
            for rec in records:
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
        return f"damaged record at byte {pos}: {exc}", None
    return None, pos + 9 + length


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
        errors: list[str] = []
        c = _from_summary(self._f, errors)
        if c is None:
            c = scan(self._f, self.size)
            if errors:
                c.summary_error = errors[0]
                if c.damage is None:  # the data is whole; its summary is cut off or damaged
                    c.damage = (f"summary after byte {c.data_end} is cut off or damaged "
                                f"({errors[0]}): no index")
        self.contents = c
        self.damage = c.damage
        #: log time from which the messages are incomplete (None: the file is whole); a file
        #: read by a scan is whole up to its last complete chunk
        self.damage_time: int | None = None
        if c.damage is not None:
            self.damage_time = self.end_time + 1 if c.chunks else self.start_time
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
                    if self.damage_time is None or refs[i].start < self.damage_time:
                        self.damage_time = refs[i].start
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

    def check(self) -> list[tuple[ChunkRef, str]]:
        """Decompress every chunk and check its CRC (what the index cannot tell); the damaged
        ones, with why. Sets `damage` and `damage_time` by the first."""
        bad: list[tuple[ChunkRef, str]] = []
        for ref in sorted(self.contents.chunks, key=lambda r: r.offset):
            try:
                check_chunk(_read_chunk(self._f, ref))
            except READ_ERRORS as exc:
                bad.append((ref, f"{type(exc).__name__}: {exc}" if not str(exc) else str(exc)))
        if bad:
            first = bad[0][0]
            more = f" ({len(bad)} of {len(self.contents.chunks)} chunks damaged)" if len(bad) > 1 else ""
            if self.damage is None:
                self.damage = f"damaged chunk at byte {first.offset}: {bad[0][1]}{more}"
            t = min(r.start for r, _ in bad)
            if self.damage_time is None or t < self.damage_time:
                self.damage_time = t
        return bad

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
