"""The recorder as a module: `logs.recorder:Recorder` (thesis 5.1, centralized logging).

A manifest places one recorder on each computer, as DEXTER did. Each one reads every sample of
the session raw (`declare_subscriber("dex/**")`, never a latest-only reader, so a camera topic
loses nothing), and starts and stops with the batch commands on `dex/control/log`
(`dexlaunch log start|stop`). Files are named `<out_dir>/<batch>/<computer>.mcap`.
"""

from __future__ import annotations

import asyncio
import os
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Literal

import zenoh
from pydantic import BaseModel, Field

from logs.mcapfile import LogWriteError
from logs.meta import computer_name, file_metadata
from logs.recording import Recording, RecordingOptions
from logs.select import TopicFilter, unlogged_topics
from topics.messages import LogCommand, LogControl
from topics.runtime import Module

MB = 1024 * 1024
#: The launcher may name the session's manifest here; it goes into every log's metadata.
ENV_MANIFEST = "DEX_MANIFEST"


class RecorderParams(BaseModel):
    model_config = {"extra": "forbid"}
    out_dir: str = Field(default="logs", description="batch folders go here")
    topics: list[str] = Field(default_factory=list, description="globs to record (all if empty)")
    exclude: list[str] = Field(default_factory=list, description="globs never recorded")
    split_size_mb: float = Field(default=0.0, ge=0.0, description="start a new file past this size (0: never)")
    split_duration_s: float = Field(default=0.0, ge=0.0, description="start a new file after this long (0: never)")
    compression: Literal["zstd", "lz4", "none"] = "zstd"
    chunk_size_mb: float = Field(default=4.0, gt=0.0, description="MCAP chunk size; a kill loses at most one chunk")
    flush_s: float = Field(default=1.0, gt=0.0, description="a chunk is written at least this often")
    queue_mb: float = Field(default=256.0, gt=0.0, description="samples waiting for the disk; beyond this they are dropped and counted")
    computer: str = Field(default="", description="computer name in file names (default: the module's, else the host name)")
    autostart: bool = Field(default=False, description="start recording at once instead of waiting for `dexlaunch log start`")
    batch: str = Field(default="", description="batch name when autostarting (default: the UTC time)")
    path: str = Field(default="", description="exact file of an autostarted recording (dexlaunch record -o)")
    manifest: str = Field(default="", description=f"manifest file to store in each log's metadata (default: ${ENV_MANIFEST})")
    follow_batches: bool = Field(default=True, description="obey `dexlaunch log start|stop`; off for a standalone `dexlaunch record`, which records its own file until it is stopped")
    on_exists: Literal["refuse", "next"] = Field(default="refuse", description="when `path` exists already: refuse (an error), or record to the next free name (path-2.mcap ...); batch files always take the next free name")


def default_batch() -> str:
    return datetime.now(UTC).strftime("%Y%m%d-%H%M%S")


class Recorder(Module):
    Params = RecorderParams

    async def setup(self) -> None:
        p: RecorderParams = self.params
        self.recording: Recording | None = None
        self.batch = ""
        self.last_error = ""
        self.done: list[Recording] = []  # finished recordings, newest last
        self.filter = TopicFilter(p.topics, [*p.exclude, *unlogged_topics()])
        self.host = computer_name(p.computer or self.computer)
        self._raw = self._bus.session.declare_subscriber("dex/**", self._on_sample)
        if p.follow_batches:
            self.on("dex/control/log", self.on_control)
        self.every(1.0, self._report)
        self._auto_batch = p.batch or default_batch()
        self.message = "idle"
        if p.autostart:
            await self._begin_recording(self._auto_batch)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        rec = self.recording  # read once: start/stop swap it from the event loop
        if rec is None:
            return
        key = str(sample.key_expr)
        if not self.filter(key):
            return
        att = sample.attachment
        rec.offer(key, sample.payload.to_bytes(), None if att is None else att.to_bytes(),
                  time.time_ns())

    def _is_path(self, batch: str) -> bool:
        return bool(self.params.path) and batch == self._auto_batch

    def file_for(self, batch: str) -> Path:
        if self._is_path(batch):
            return Path(self.params.path)
        return Path(self.params.out_dir) / batch / f"{self.host}.mcap"

    async def on_control(self, msg: LogControl) -> None:
        if msg.command == LogCommand.START:
            batch = msg.batch or default_batch()
            if self.recording is not None and self.batch == batch:
                return  # the command is repeated so every recorder hears it: idempotent
            await self._end_recording()
            await self._begin_recording(batch)
        elif msg.command == LogCommand.STOP:
            await self._end_recording()

    async def _begin_recording(self, batch: str) -> None:
        p: RecorderParams = self.params
        opts = RecordingOptions(
            compression=p.compression, chunk_bytes=int(p.chunk_size_mb * MB),
            split_bytes=int(p.split_size_mb * MB), split_seconds=p.split_duration_s,
            flush_seconds=p.flush_s, queue_bytes=int(p.queue_mb * MB),
            metadata=file_metadata(self.host, batch, p.manifest or os.environ.get(ENV_MANIFEST, "")),
            on_exists=p.on_exists if self._is_path(batch) else "next")
        try:
            self.recording = await asyncio.to_thread(Recording, self.file_for(batch), opts)
        except (LogWriteError, OSError) as exc:
            self.last_error = (str(exc) if self._is_path(batch) else
                               f"cannot record batch {batch}: {exc}")
            self.message = self.last_error
            self.errors += 1
            return
        self.batch = batch
        self.last_error = ""
        self.message = self.describe()

    async def _end_recording(self) -> None:
        rec, self.recording = self.recording, None
        if rec is not None:
            await asyncio.to_thread(rec.stop)
            self.done.append(rec)
            if rec.error:
                self.last_error = rec.error
            self.message = self.last_error or "idle"

    def _report(self) -> None:
        rec = self.recording
        if rec is not None and rec.error:
            self.last_error = rec.error
            self.recording = None
            self.done.append(rec)
            self.errors += 1
        self.message = self.last_error or (self.describe() if rec else "idle")

    def describe(self) -> str:
        rec = self.recording
        if rec is None:
            return "idle"
        s = rec.stats
        return (f"batch {self.batch}: {s.written} msgs, {s.bytes_in / MB:.1f} MB, "
                f"{s.dropped} dropped, {s.malformed} malformed")

    async def teardown(self) -> None:
        self._raw.undeclare()
        await self._end_recording()

