"""Runs on disk: MCAP files as the logs module writes them (msgpack codec envelopes; schema =
the message's SCHEMA) and a plain JSON list of poses. `read_true_poses` takes either, so
`dexlaunch eval` scores a recorded live run and an offline lockstep run alike.

MCAP files are read with the logs' own damage-tolerant reader (`logs/reader.py`, as `log info`
and `play` read them): a killed recorder's file (no summary) or one with a damaged chunk gives
what was readable before the damage, and the damage (file, byte, reason) is reported to the
caller, who says so (docs/logs.md "What can be lost").
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TypeVar

from mcap.writer import Writer

from topics.codec import DecodeError, decode, encode
from topics.messages import LineReport, Message, TruePose

TRUTH_TOPIC = "dex/truth/pose"
M = TypeVar("M", bound=Message)


class LogError(ValueError):
    """A run file that cannot be scored; the message names the file."""


def write_mcap(path: Path, topics: dict[str, Iterable[Message]]) -> None:
    """Messages to an MCAP file, each at its stamp as log time."""
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="dexter-lanes hal.sim")
        rows: list[tuple[int, int, bytes]] = []
        for topic, msgs in topics.items():
            msgs = list(msgs)
            if not msgs:
                continue
            schema = msgs[0].SCHEMA
            sid = w.register_schema(name=schema, encoding="", data=b"")
            cid = w.register_channel(topic=topic, message_encoding="msgpack", schema_id=sid)
            rows.extend((m.stamp, cid, encode(m)) for m in msgs)
        for stamp, cid, data in sorted(rows, key=lambda r: (r[0], r[1])):
            w.add_message(channel_id=cid, log_time=stamp, publish_time=stamp, data=data)
        w.finish()


def write_json(path: Path, poses: Iterable[TruePose]) -> None:
    path.write_text(json.dumps([p.model_dump(mode="json") for p in poses]))


def _check_file(path: Path) -> None:
    if path.is_dir():
        raise LogError(f"{path}: is a directory, not a run file")
    if not path.is_file():
        raise LogError(f"{path}: no such file")


def read_true_poses(path: Path, topic: str = TRUTH_TOPIC,
                    damage: list[str] | None = None) -> list[TruePose]:
    """TruePose messages of a run file (.mcap, or a JSON list of TruePose objects). A damaged
    MCAP file gives the poses before the damage, and `damage` (if given) gets its description."""
    path = Path(path)
    _check_file(path)
    if path.suffix.lower() == ".json":
        return _finite(path, _json_poses(path))
    hurt: list[str] = []
    out, bad = _decoded(path, TruePose, lambda t: t == topic, hurt)
    if damage is not None:
        damage.extend(hurt)
    if not out:
        why = [f"{bad} could not be decoded"] if bad else []
        why += [f"the file {d}" for d in hurt]
        raise LogError(f"{path}: no {topic} messages" + (f" ({'; '.join(why)})" if why else ""))
    return _finite(path, out)


def _json_poses(path: Path) -> list[TruePose]:
    try:
        text = path.read_text()
    except OSError as exc:
        raise LogError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise LogError(f"{path}: not a JSON list of TruePose objects ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, list):  # iterating {} would give no poses, and an object its keys
        kind = "an object" if isinstance(data, dict) else "a single value"
        raise LogError(f"{path}: not a JSON list of TruePose objects (it holds {kind})")
    if not data:
        raise LogError(f"{path}: no poses (an empty list)")
    try:
        return [TruePose.model_validate(d) for d in data]
    except (ValueError, TypeError) as exc:
        raise LogError(f"{path}: not a JSON list of TruePose objects ({str(exc).splitlines()[0]})") from None


def _finite(path: Path, poses: list[TruePose]) -> list[TruePose]:
    """The poses, or LogError naming the first non-finite value: Python's json reads NaN and
    Infinity, msgpack carries them, and one gives NaN scores (and invalid JSON out)."""
    for i, pose in enumerate(poses):
        for name, value in pose:
            if isinstance(value, float) and not math.isfinite(value):
                raise LogError(f"{path}: pose {i} (counting from 0): {name} is {value}, not a finite number")
    return poses


def _decoded(path: Path, model: type[M], wanted: Callable[[str], bool],
             damage: list[str] | None = None) -> tuple[list[M], int]:
    """The `model` messages of the MCAP file's topics that `wanted` accepts, in log order, and
    how many did not decode. A damaged file gives what was read before the damage, and the
    damage ("damaged chunk at byte N: why") goes into `damage`; LogError for a file that is not
    MCAP at all."""
    from logs.reader import READ_ERRORS, LogOpenError, LogReader  # the damage-tolerant reader

    out: list[M] = []
    bad = 0
    try:
        with LogReader(str(path)) as reader:
            for rec in reader.messages(keep=wanted):
                try:
                    out.append(decode(model, rec.data))
                except DecodeError:
                    bad += 1
            hurt = reader.damage
    except LogOpenError as exc:
        raise LogError(str(exc)) from None  # names the file: "F: not an MCAP file (...)"
    except READ_ERRORS as exc:  # the reader stops at damage itself; this is a last resort
        hurt = f"could not be read past message {len(out) + bad} ({type(exc).__name__}: {exc})"
        if not out:
            raise LogError(f"{path}: not a readable MCAP file ({hurt})") from None
    if hurt and damage is not None:
        damage.append(hurt)
    return out, bad


def read_line_reports(path: Path, damage: list[str] | None = None) -> list[LineReport]:
    """Every detector report (dex/detect/*/lines) of an MCAP run file, in log order; none for a
    JSON file of poses. Reports that do not decode are skipped; a damaged file gives those
    before the damage, described in `damage`."""
    path = Path(path)
    if path.suffix.lower() == ".json":
        return []
    return _decoded(path, LineReport,
                    lambda t: t.startswith("dex/detect/") and t.endswith("/lines"), damage)[0]
