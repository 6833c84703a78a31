"""A chunked, indexed MCAP writer that survives a full disk (thesis 5.1 logging; MCAP spec).

Built from `mcap.records`, so every file is plain MCAP that a stock reader opens: chunks
compressed with zstd or lz4, a message index after every chunk, and a summary (schemas,
channels, statistics, chunk and metadata indexes, summary offsets) at the end.

Why not `mcap.writer.Writer`: a recorder must know where the last complete chunk ends, so that
after a failed write (disk full, file size limit) it can cut the file back there and still
finish a valid summary; and it must copy a 600 KB frame as few times as it can. The stock
writer keeps that state private and copies each message through several BytesIO buffers.
"""

from __future__ import annotations

import os
import struct
import zlib
from collections import defaultdict
from dataclasses import dataclass, field

import lz4.frame
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

MAGIC = b"\x89MCAP0\r\n"
LIBRARY = "dexter-lanes logs"
COMPRESSIONS = ("zstd", "lz4", "none")
_MSG_HEAD = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, log, publish
_CHUNK_HEAD = struct.Struct("<BQQQQI")  # opcode, length, start, end, uncompressed size, crc


class LogWriteError(OSError):
    """Writing the log failed; `path` and the OS reason say where and why."""

    def __str__(self) -> str:  # the message names the file and the reason; no "[Errno N]"
        return str(self.strerror) if self.strerror else super().__str__()


def _compressor(name: str):
    if name == "zstd":
        zc = zstandard.ZstdCompressor(level=1)  # level 1: ~2x faster than the default, same ratio on images
        return zc.compress
    if name == "lz4":
        return lambda data: lz4.frame.compress(data, compression_level=0)
    if name == "none":
        return None
    raise ValueError(f"compression must be one of {', '.join(COMPRESSIONS)}, not {name!r}")


@dataclass
class _Chunk:
    parts: list[bytes | memoryview] = field(default_factory=list)
    size: int = 0
    start: int = 0
    end: int = 0
    count: int = 0
    index: dict[int, list[tuple[int, int]]] = field(default_factory=lambda: defaultdict(list))
    counts: dict[int, int] = field(default_factory=lambda: defaultdict(int))


class McapLogWriter:
    """One MCAP file. Not thread-safe: one writer thread owns it."""

    def __init__(self, path: str, *, compression: str = "zstd",
                 chunk_bytes: int = 4 * 1024 * 1024, library: str = LIBRARY,
                 exclusive: bool = False) -> None:
        """`exclusive`: never replace a file; one that exists already raises LogWriteError with
        errno EEXIST (atomic, so two recorders cannot both take one name)."""
        self.path = path
        self.compression = compression
        self._compress = _compressor(compression)
        self.chunk_bytes = chunk_bytes
        try:
            mode = os.O_EXCL if exclusive else os.O_TRUNC
            self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | mode, 0o644)
        except FileExistsError as exc:
            raise LogWriteError(exc.errno, f"log file {path} exists already") from exc
        except OSError as exc:
            raise LogWriteError(exc.errno, f"cannot create log file {path}: {exc.strerror}") from exc
        self._pos = 0
        self.good_offset = 0  # end of the last complete chunk and its message indexes
        self._schemas: dict[str, Schema] = {}
        self._channels: dict[str, Channel] = {}
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = defaultdict(int)
        self.message_count = 0
        self.start_time = 0
        self.end_time = 0
        self._chunk = _Chunk()
        self.closed = False
        rb = RecordBuilder()
        Header(profile="", library=library).write(rb)
        self._write(MAGIC, rb.end())
        self.good_offset = self._pos

    # ---- low level ----------------------------------------------------------------------------
    def _write(self, *parts: bytes | memoryview) -> None:
        for part in parts:
            view = memoryview(part)
            while view:
                try:
                    n = os.write(self._fd, view)
                except OSError as exc:
                    raise LogWriteError(exc.errno, f"writing {self.path}: {exc.strerror}") from exc
                self._pos += n
                view = view[n:]

    @property
    def bytes_written(self) -> int:
        return self._pos + self._chunk.size

    # ---- content ------------------------------------------------------------------------------
    def channel(self, topic: str, schema_name: str, schema_encoding: str = "jsonschema",
                schema_data: bytes = b"", message_encoding: str = "msgpack") -> int:
        """The id of `topic`'s channel, declaring it (and its schema) on first use."""
        ch = self._channels.get(topic)
        if ch is not None:
            return ch.id
        schema_id = 0
        if schema_name:
            schema = self._schemas.get(schema_name)
            if schema is None:
                enc = schema_encoding if schema_data else ""
                schema = Schema(id=len(self._schemas) + 1, name=schema_name, encoding=enc,
                                data=schema_data)
                self._schemas[schema_name] = schema
                self._add_record(schema)
            schema_id = schema.id
        ch = Channel(id=len(self._channels) + 1, topic=topic, message_encoding=message_encoding,
                     schema_id=schema_id, metadata={})
        self._channels[topic] = ch
        self._add_record(ch)
        return ch.id

    def _add_record(self, record: Schema | Channel) -> None:
        rb = RecordBuilder()
        record.write(rb)
        data = rb.end()
        self._chunk.parts.append(data)
        self._chunk.size += len(data)

    def write(self, channel_id: int, log_time: int, publish_time: int,
              data: bytes | memoryview, sequence: int = 0) -> None:
        c = self._chunk
        if c.count == 0:
            c.start = c.end = log_time
        else:
            c.start = min(c.start, log_time)
            c.end = max(c.end, log_time)
        c.index[channel_id].append((log_time, c.size))
        head = _MSG_HEAD.pack(Opcode.MESSAGE, 22 + len(data), channel_id, sequence & 0xFFFFFFFF,
                              log_time, publish_time)
        c.parts.append(head)
        c.parts.append(data)
        c.size += len(head) + len(data)
        c.count += 1
        c.counts[channel_id] += 1
        if c.size >= self.chunk_bytes:
            self.flush_chunk()

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self.flush_chunk()
        rb = RecordBuilder()
        Metadata(name=name, metadata=data).write(rb)
        rec = rb.end()
        offset = self._pos
        self._write(rec)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(rec), name=name))
        self.good_offset = self._pos

    def flush_chunk(self) -> None:
        """Write the chunk in progress (if it has messages) and its message indexes."""
        c = self._chunk
        if c.count == 0:
            return
        raw = b"".join(c.parts)
        crc = zlib.crc32(raw)
        data = self._compress(raw) if self._compress else raw
        name = self.compression if self._compress else ""
        comp = name.encode()
        length = 8 * 3 + 4 + 4 + len(comp) + 8 + len(data)
        head = _CHUNK_HEAD.pack(Opcode.CHUNK, length, c.start, c.end, len(raw), crc)
        start = self._pos
        self._write(head, struct.pack("<I", len(comp)), comp, struct.pack("<Q", len(data)), data)
        chunk_len = self._pos - start
        rb = RecordBuilder()
        offsets: dict[int, int] = {}
        for ch_id, records in c.index.items():
            offsets[ch_id] = self._pos + rb.count
            MessageIndex(channel_id=ch_id, records=records).write(rb)
        idx = rb.end()
        self._write(idx)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=c.start, message_end_time=c.end, chunk_start_offset=start,
            chunk_length=chunk_len, message_index_offsets=offsets, message_index_length=len(idx),
            compression=name, compressed_size=len(data), uncompressed_size=len(raw)))
        # Counted only once the chunk is on disk, so a cut-off chunk is not in the statistics.
        self.start_time = c.start if self.message_count == 0 else min(self.start_time, c.start)
        self.end_time = max(self.end_time, c.end)
        self.message_count += c.count
        for ch_id, n in c.counts.items():
            self._counts[ch_id] += n
        self.good_offset = self._pos
        self._chunk = _Chunk()

    # ---- finishing ----------------------------------------------------------------------------
    def _summary(self, summary_start: int) -> bytes:
        rb = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: int, records: list) -> None:
            if not records:
                return
            begin = rb.count
            for r in records:
                r.write(rb)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + begin,
                                         group_length=rb.count - begin))

        group(Opcode.SCHEMA, list(self._schemas.values()))
        group(Opcode.CHANNEL, list(self._channels.values()))
        group(Opcode.STATISTICS, [Statistics(
            message_count=self.message_count, schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=0,
            metadata_count=len(self._metadata_indexes), chunk_count=len(self._chunk_indexes),
            message_start_time=self.start_time, message_end_time=self.end_time,
            channel_message_counts=dict(self._counts))])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        offset_start = summary_start + rb.count
        for o in offsets:
            o.write(rb)
        body = rb.end()
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(body))
        rb2 = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=offset_start,
               summary_crc=crc).write(rb2)
        return body + rb2.end() + MAGIC

    def _finish_at(self, offset: int) -> None:
        os.ftruncate(self._fd, offset)
        os.lseek(self._fd, offset, os.SEEK_SET)
        self._pos = offset
        rb = RecordBuilder()
        DataEnd(data_section_crc=0).write(rb)
        self._write(rb.end())
        self._write(self._summary(self._pos))

    def close(self) -> None:
        """Finish the file: last chunk, data end, summary, footer."""
        if self.closed:
            return
        try:
            self.flush_chunk()
            self._finish_at(self._pos)
        except LogWriteError:
            self.abort()
            raise
        finally:
            self._close_fd()

    def abort(self) -> None:
        """After a failed write: drop the chunk in progress, cut the file back to the last
        complete chunk and finish it there, so what was written stays a valid file."""
        if self.closed:
            return
        self._chunk = _Chunk()
        try:
            self._finish_at(self.good_offset)
        except (LogWriteError, OSError):
            # No room even for the summary: leave the data section, which `log recover` reads.
            try:
                os.ftruncate(self._fd, self.good_offset)
            except OSError:
                pass
        finally:
            self._close_fd()

    def _close_fd(self) -> None:
        if not self.closed:
            self.closed = True
            os.close(self._fd)
