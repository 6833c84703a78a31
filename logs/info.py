"""`dexlaunch log info`: topics, counts, rates, duration and time range of a log, like `mcap info`."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from datetime import UTC, datetime

from logs.reader import LogReader


@dataclass
class TopicInfo:
    topic: str
    schema: str
    count: int
    rate_hz: float


@dataclass
class LogInfo:
    path: str
    size: int
    start: int
    end: int
    messages: int
    chunks: int
    indexed: bool
    topics: list[TopicInfo] = field(default_factory=list)
    metadata: dict[str, str] = field(default_factory=dict)
    damage: str | None = None

    @property
    def duration_s(self) -> float:
        return max(0, self.end - self.start) / 1e9


def log_info(path: str, check: bool = True) -> LogInfo:
    """From the summary when there is one; by reading the messages up to the damage otherwise.
    `check`: decompress every chunk the summary lists and check its CRC, since the summary
    alone cannot tell a damaged chunk (about 0.1 s per 100 MB)."""
    with LogReader(path) as r:
        c = r.contents
        if check and c.indexed:
            r.check()
        counts: dict[str, int] = Counter()
        if c.counts is not None:
            for ch_id, n in c.counts.items():
                counts[c.channels[ch_id].topic] += n
        else:
            for rec in r.messages():
                counts[rec.topic] += 1
        start, end = r.start_time, r.end_time
        duration = max(0, end - start) / 1e9
        schemas = r.topics()
        topics = [TopicInfo(t, schemas.get(t, ""), n, n / duration if duration > 0 else 0.0)
                  for t, n in sorted(counts.items())]
        return LogInfo(path, r.size, start, end, sum(counts.values()), len(c.chunks), c.indexed,
                       topics, {k: v for k, v in r.metadata().items() if k != "manifest"},
                       r.damage)


def _stamp(ns: int) -> str:
    return datetime.fromtimestamp(ns / 1e9, UTC).strftime("%Y-%m-%d %H:%M:%S.%f")[:-3] + " UTC"


def format_info(info: LogInfo) -> str:
    lines = [
        f"file:      {info.path}",
        f"size:      {info.size / 1e6:.3f} MB",
        f"messages:  {info.messages}",
        f"chunks:    {info.chunks}" + ("" if info.indexed else " (no index: run `dexlaunch log recover`)"),
        f"duration:  {info.duration_s:.3f} s",
        f"start:     {_stamp(info.start)} ({info.start})",
        f"end:       {_stamp(info.end)} ({info.end})",
    ]
    for k in ("computer", "batch", "package_version", "git_revision", "manifest_path"):
        if info.metadata.get(k):
            lines.append(f"{k + ':':<10} {info.metadata[k]}")
    width = max((len(t.topic) for t in info.topics), default=5)
    lines.append(f"topics:    {len(info.topics)}")
    for t in info.topics:
        lines.append(f"  {t.topic:<{width}}  {t.count:>8} msgs  {t.rate_hz:>8.2f} Hz  {t.schema}")
    return "\n".join(lines)
