"""Runs on disk: MCAP files as the logs module writes them (msgpack codec envelopes; schema =
the message's SCHEMA) and a plain JSON list of poses. `read_true_poses` takes either, so
`dexlaunch eval` scores a recorded live run and an offline lockstep run alike.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TypeVar

from mcap.reader import make_reader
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


def read_true_poses(path: Path, topic: str = TRUTH_TOPIC) -> list[TruePose]:
    """TruePose messages of a run file (.mcap, or a JSON list of TruePose objects)."""
    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such file")
    if path.suffix.lower() == ".json":
        try:
            return [TruePose.model_validate(d) for d in json.loads(path.read_text())]
        except (ValueError, TypeError) as exc:
            raise LogError(f"{path}: not a JSON list of TruePose objects ({str(exc).splitlines()[0]})") from None
    out, bad = _decoded(path, TruePose, lambda t: t == topic)
    if not out:
        raise LogError(f"{path}: no {topic} messages" + (f" ({bad} could not be decoded)" if bad else ""))
    return out


def _decoded(path: Path, model: type[M], wanted: Callable[[str], bool]) -> tuple[list[M], int]:
    """The `model` messages of the MCAP file's topics that `wanted` accepts, in log order, and
    how many did not decode. A damaged file gives what was read before the damage; LogError
    if nothing could be read."""
    out: list[M] = []
    bad = 0
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()  # None for a file cut short: then read it all
            if summary is None:
                messages = (m for m in reader.iter_messages() if wanted(m[1].topic))
            else:
                topics = [ch.topic for ch in summary.channels.values() if wanted(ch.topic)]
                messages = reader.iter_messages(topics=topics) if topics else iter(())
            for _schema, _channel, message in messages:
                try:
                    out.append(decode(model, message.data))
                except DecodeError:
                    bad += 1
    except Exception as exc:  # the mcap reader raises several types on a damaged file
        if not out:
            raise LogError(f"{path}: not a readable MCAP file ({type(exc).__name__}: {exc})") from None
    return out, bad


def read_line_reports(path: Path) -> list[LineReport]:
    """Every detector report (dex/detect/*/lines) of an MCAP run file, in log order; none for a
    JSON file of poses. Reports that do not decode are skipped."""
    path = Path(path)
    if path.suffix.lower() == ".json":
        return []
    return _decoded(path, LineReport, lambda t: t.startswith("dex/detect/") and t.endswith("/lines"))[0]
