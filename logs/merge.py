"""`dexlaunch log merge`: one batch (a file per computer, maybe split) into one time-ordered file.

A merge never reads or overwrites its own output: an output that is one of the inputs is
refused, an earlier merge's output lying in the batch folder is left out of the inputs, and an
existing output is replaced only when forced. When `log recover` left `X.recovered.mcap` next to
`X.mcap`, only the recovered copy is read (both hold the same messages).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from logs.mcapfile import McapLogWriter
from logs.meta import schema_json
from logs.reader import LogOpenError, LogReader, merged, same_file

RECOVERED = ".recovered.mcap"


class MergeRefused(ValueError):
    """A merge that would destroy or re-read data (exit 2); the message names the path."""


@dataclass
class MergeResult:
    out: str
    files: list[str]
    messages: int
    damage: list[str]
    notes: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)  # "path: why" of inputs left out


def batch_files(batch_dir: Path, notes: list[str] | None = None) -> list[Path]:
    """The batch's .mcap files, sorted; of `X.mcap` and `X.recovered.mcap` only the latter
    (with a note appended to `notes`)."""
    files = sorted(p for p in batch_dir.glob("*.mcap") if p.is_file())
    names = {p.name for p in files}
    out = []
    for p in files:
        if not p.name.endswith(RECOVERED) and p.name[: -len(".mcap")] + RECOVERED in names:
            if notes is not None:
                notes.append(f"{p} has a recovered copy; merging "
                             f"{p.with_name(p.name[: -len('.mcap')] + RECOVERED).name} instead")
            continue
        out.append(p)
    return out


def _merged_output(path: Path) -> bool:
    """Whether `path` is an earlier `log merge`'s output (its metadata names what it merged)."""
    try:
        with LogReader(str(path)) as r:
            return "merged_from" in r.metadata()
    except LogOpenError:
        return False


def merge_batch(batch_dir: Path, out: str, compression: str = "zstd", *,
                force: bool = False) -> MergeResult:
    """Merge the batch folder into `out`. MergeRefused for an output that is one of the batch's
    files, that exists (unless `force`), or a folder with nothing to merge."""
    notes: list[str] = []
    inputs = batch_files(batch_dir, notes)
    for p in sorted(batch_dir.glob("*.mcap")):
        if p.is_file() and same_file(p, out):
            if not _merged_output(p):
                raise MergeRefused(f"{out} is one of the batch's own files ({p}): merging into it "
                                   "would destroy it; write the merge elsewhere")
            notes.append(f"{p} is the output (an earlier merge): left out of the inputs")
            inputs = [q for q in inputs if q != p]
    if os.path.isdir(out):
        raise MergeRefused(f"{out}: is a folder; -o takes the file to write")
    if os.path.exists(out) and not force:
        raise MergeRefused(f"{out} exists already; give --force to overwrite it")
    readers: list[LogReader] = []
    skipped: list[str] = []
    try:
        for p in inputs:
            try:
                readers.append(LogReader(str(p)))
            except LogOpenError as exc:
                skipped.append(str(exc))
        if not readers:
            what = "no readable .mcap files" if inputs else "no .mcap files"
            raise MergeRefused(f"{batch_dir}: {what} in the batch folder")
        res = merge([], out, compression, readers=readers)
        res.notes, res.skipped = notes, skipped
        return res
    finally:
        for r in readers:
            r.close()


def merge(inputs: list[Path], out: str, compression: str = "zstd", *,
          readers: list[LogReader] | None = None) -> MergeResult:
    """Merge the files `inputs` (or the open `readers`) into `out`, which must be none of them."""
    for p in inputs:
        if same_file(p, out):
            raise MergeRefused(f"{out} is one of the inputs: merging into it would destroy it")
    own = readers is None
    readers = [LogReader(str(p)) for p in inputs] if readers is None else readers
    try:
        writer = McapLogWriter(out, compression=compression)
        for r in readers:  # always: it also marks the file as a merge's output
            writer.add_metadata("dexter", {**r.metadata(), "merged_from": r.path})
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
        if own:
            for r in readers:
                r.close()
