"""`dexlaunch log merge`: one batch (a file per computer, maybe split) into one time-ordered file."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from logs.mcapfile import McapLogWriter
from logs.meta import schema_json
from logs.reader import LogReader, merged


@dataclass
class MergeResult:
    out: str
    files: list[str]
    messages: int
    damage: list[str]


def batch_files(batch_dir: Path) -> list[Path]:
    return sorted(p for p in batch_dir.glob("*.mcap") if p.is_file())


def merge(inputs: list[Path], out: str, compression: str = "zstd") -> MergeResult:
    readers = [LogReader(str(p)) for p in inputs]
    try:
        writer = McapLogWriter(out, compression=compression)
        for r in readers:
            meta = r.metadata()
            if meta:
                writer.add_metadata("dexter", {**meta, "merged_from": r.path})
        n = 0
        schemas: dict[str, bytes] = {}
        for r in readers:
            for sc in r.contents.schemas.values():
                schemas.setdefault(sc.name, sc.data)
        for rec in merged(readers):
            data = schemas.get(rec.schema) or schema_json(rec.schema)
            ch = writer.channel(rec.topic, rec.schema, schema_data=data)
            writer.write(ch, rec.log_time, rec.publish_time, rec.data)
            n += 1
        writer.close()
        return MergeResult(out, [r.path for r in readers], n,
                           [f"{r.path}: {r.damage}" for r in readers if r.damage])
    finally:
        for r in readers:
            r.close()
