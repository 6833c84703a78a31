"""One recording: a bounded queue, a writer thread and the split files (thesis 5.1 logging).

The bus thread only hands over bytes (`offer`); re-packing, indexing, compression and disk I/O
happen on the writer thread. When the queue is full the newest sample is dropped and counted:
a recorder that falls behind says so instead of blocking the bus.
"""

from __future__ import annotations

import collections
import errno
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


def other_name(base: Path, k: int) -> Path:
    """The k-th other name (k >= 2) for a recording whose name is taken: sim.mcap -> sim-2.mcap."""
    return base.with_name(f"{base.stem}-{k}{base.suffix}")


#: Other names tried before giving up (a folder with this many recordings of one name is odd).
MAX_OTHER_NAMES = 999


@dataclass
class RecordingOptions:
    compression: str = "zstd"
    chunk_bytes: int = 4 * 1024 * 1024
    split_bytes: int = 0  # 0: never split on size
    split_seconds: float = 0.0  # 0: never split on time
    flush_seconds: float = 1.0  # a chunk is closed at least this often: bounds what a kill loses
    queue_bytes: int = 256 * 1024 * 1024
    metadata: dict[str, str] = field(default_factory=dict)
    # A recording never replaces a file. When its name is taken: "refuse" (LogWriteError), or
    # "next": the next free name (sim-2.mcap ...; a batch started again, two recorders started
    # in the same second). A split whose name is taken skips to the next free split number.
    on_exists: str = "refuse"


@dataclass
class RecordingStats:
    received: int = 0
    written: int = 0
    dropped: int = 0
    malformed: int = 0
    bytes_in: int = 0
    files: list[str] = field(default_factory=list)
    topics: dict[str, int] = field(default_factory=dict)  # messages written per topic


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
    def _create(self, path: Path) -> McapLogWriter:
        return McapLogWriter(str(path), compression=self.opts.compression,
                             chunk_bytes=self.opts.chunk_bytes, exclusive=True)

    def _first(self) -> McapLogWriter:
        """File 0: `base`, or with on_exists "next" the first free other name (which then is
        the base of the splits)."""
        first = self.base
        for k in range(1, MAX_OTHER_NAMES + 1):
            path = first if k == 1 else other_name(first, k)
            try:
                w = self._create(path)
            except LogWriteError as exc:
                if exc.errno != errno.EEXIST:
                    raise
                if self.opts.on_exists != "next":
                    raise LogWriteError(errno.EEXIST, f"log file {path} exists already: choose "
                                        "another name, or move that file away (a recording "
                                        "never replaces one)") from exc
                continue
            if k > 1:
                log.info("%s is taken: recording to %s", first, path)
            self.base = path
            return w
        raise LogWriteError(errno.EEXIST, f"log file {first} and {MAX_OTHER_NAMES - 1} other "
                            "names for it exist already")

    def _split(self, n: int) -> tuple[int, McapLogWriter]:
        """Split `n`, or the next number whose file is free (a stale split is left alone)."""
        for m in range(n, n + MAX_OTHER_NAMES):
            try:
                return m, self._create(split_path(self.base, m))
            except LogWriteError as exc:
                if exc.errno != errno.EEXIST:
                    raise
        raise LogWriteError(errno.EEXIST, f"splits {n}..{n + MAX_OTHER_NAMES - 1} of "
                            f"{self.base} exist already")

    def _open(self, n: int) -> McapLogWriter:
        if n == 0:
            w = self._first()
        else:
            n, w = self._split(n)
            self._n = n
        path = split_path(self.base, n)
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
        except Exception as exc:  # noqa: BLE001 - a dead writer must say so, not go quiet
            self.error = str(exc) if isinstance(exc, LogWriteError) else f"writer failed: {type(exc).__name__}: {exc}"
            log.error("recording stopped: %s", self.error)
            with self._cv:
                self._accepting = False
                self._q.clear()
                self._q_bytes = 0
            self._writer.abort()

    def _write(self, key: str, payload: bytes, attachment: bytes | None, log_time: int) -> None:
        try:
            data, schema, stamp = from_sample(payload, attachment)
        except DecodeError as exc:
            self.stats.malformed += 1
            STATS.malformed(key, exc.reason)  # counted per topic in the recorder's status too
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
        self.stats.topics[key] = self.stats.topics.get(key, 0) + 1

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
