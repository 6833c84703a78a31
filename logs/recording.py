"""One recording: a bounded queue, a writer thread and the split files (thesis 5.1 logging).

The bus thread only hands over bytes (`offer`); re-packing, indexing, compression and disk I/O
happen on the writer thread. When the queue is full the newest sample is dropped and counted:
a recorder that falls behind says so instead of blocking the bus.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from logs.mcapfile import LogWriteError, McapLogWriter
from logs.meta import schema_json
from logs.payload import from_sample
from topics.bus.stats import STATS
from topics.codec import DecodeError

log = logging.getLogger("logs.recording")


def split_path(base: Path, n: int) -> Path:
    """File `n` of a split recording: base.mcap, base_001.mcap, base_002.mcap ..."""
    return base if n == 0 else base.with_name(f"{base.stem}_{n:03d}{base.suffix}")


@dataclass
class RecordingOptions:
    compression: str = "zstd"
    chunk_bytes: int = 4 * 1024 * 1024
    split_bytes: int = 0  # 0: never split on size
    split_seconds: float = 0.0  # 0: never split on time
    flush_seconds: float = 1.0  # a chunk is closed at least this often: bounds what a kill loses
    queue_bytes: int = 256 * 1024 * 1024
    metadata: dict[str, str] = field(default_factory=dict)


@dataclass
class RecordingStats:
    received: int = 0
    written: int = 0
    dropped: int = 0
    malformed: int = 0
    bytes_in: int = 0
    files: list[str] = field(default_factory=list)


class Recording:
    """Records samples offered from any thread into `base` (and its splits) until `stop()`."""

    def __init__(self, base: Path, options: RecordingOptions) -> None:
        self.base = base
        self.opts = options
        self.stats = RecordingStats()
        self.error: str | None = None
        self._q: collections.deque[tuple[str, bytes, bytes | None, int]] = collections.deque()
        self._q_bytes = 0
        self._cv = threading.Condition()
        self._stopping = False
        self._accepting = True
        try:
            base.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise LogWriteError(exc.errno, f"cannot make the folder of log file {base}: "
                                f"{exc.strerror} ({exc.filename})") from exc
        self._n = 0
        self._writer = self._open(0)  # raises LogWriteError: the caller reports it
        self._thread = threading.Thread(target=self._run, name="log-writer", daemon=True)
        self._thread.start()

    # ---- producer side (bus threads) ----------------------------------------------------------
    def offer(self, key: str, payload: bytes, attachment: bytes | None, log_time: int) -> bool:
        size = len(payload) + (len(attachment) if attachment else 0)
        with self._cv:
            self.stats.received += 1
            if not self._accepting:
                return False
            if self._q_bytes + size > self.opts.queue_bytes:
                self.stats.dropped += 1
                STATS.dropped(key)  # shows in the recorder's status, per topic
                return False
            self._q.append((key, payload, attachment, log_time))
            self._q_bytes += size
            self.stats.bytes_in += size
            self._cv.notify()
        return True

    # ---- writer thread ------------------------------------------------------------------------
    def _open(self, n: int) -> McapLogWriter:
        path = split_path(self.base, n)
        w = McapLogWriter(str(path), compression=self.opts.compression,
                          chunk_bytes=self.opts.chunk_bytes)
        if self.opts.metadata:
            w.add_metadata("dexter", {**self.opts.metadata, "split_index": str(n)})
        self.stats.files.append(str(path))
        self._file_t0: int | None = None
        self._in_file = 0
        return w

    def _next(self, timeout: float) -> tuple[str, bytes, bytes | None, int] | None:
        with self._cv:
            if not self._q and not self._stopping:
                self._cv.wait(timeout)
            if not self._q:
                return None
            item = self._q.popleft()
            self._q_bytes -= len(item[1]) + (len(item[2]) if item[2] else 0)
            return item

    def _run(self) -> None:
        last_flush = time.monotonic()
        try:
            while True:
                item = self._next(0.2)
                if item is not None:
                    self._write(*item)
                elif self._stopping:
                    break
                now = time.monotonic()
                if now - last_flush >= self.opts.flush_seconds:
                    self._writer.flush_chunk()
                    last_flush = now
            self._writer.close()
        except LogWriteError as exc:
            self.error = str(exc)
            log.error("recording stopped: %s", exc)
            with self._cv:
                self._accepting = False
                self._q.clear()
                self._q_bytes = 0
            self._writer.abort()

    def _write(self, key: str, payload: bytes, attachment: bytes | None, log_time: int) -> None:
        try:
            data, schema, stamp = from_sample(payload, attachment)
        except DecodeError:
            self.stats.malformed += 1
            return
        w = self._writer
        if self._file_t0 is None:
            self._file_t0 = log_time
        o = self.opts
        full = bool(o.split_bytes) and w.bytes_written >= o.split_bytes
        old = bool(o.split_seconds) and log_time - self._file_t0 >= o.split_seconds * 1e9
        if (full or old) and self._in_file:
            w.close()
            self._n += 1
            w = self._writer = self._open(self._n)
            self._file_t0 = log_time
        ch = w.channel(key, schema, schema_data=schema_json(schema))
        w.write(ch, log_time, stamp, data)
        self._in_file += 1
        self.stats.written += 1

    # ---- control ------------------------------------------------------------------------------
    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    def stop(self, timeout: float = 30.0) -> None:
        """Write out what is queued, finish the file. Safe to call twice."""
        with self._cv:
            self._accepting = False
            self._stopping = True
            self._cv.notify()
        self._thread.join(timeout)
