"""Turning a Zenoh sample into a message, and a message into a Zenoh put.

Big arrays (camera frames) go out of band: the pixels are the payload and the small msgpack
header rides as the sample's attachment, so a reader validates the header, not the pixels
(notes/zenoh.md "Codec costs"). Between peers on one host Zenoh carries such payloads through
its shared memory transport by itself (`transport/shared_memory`, on by default).

We measured explicit SHM buffers (`zenoh.shm.ShmProvider`) too, and they were slower here:
`ZShmMut` takes only bytes/bytearray, not a memoryview, so the frame is copied twice on the
way in; the implicit path copies it once (bench/transport.py, docs/bus.md).

A sample with no attachment is a plain self-contained payload.
"""

from __future__ import annotations

import threading
from typing import Any

import zenoh

from topics import codec
from topics.messages import Message


class Encoder:
    """Encodes messages of one publisher; keeps a scratch buffer so big puts copy once."""

    def __init__(self) -> None:
        self._scratch = bytearray()
        self._lock = threading.Lock()

    def put(self, target: Any, msg: Message) -> None:
        """`target` is a zenoh.Publisher (put(payload, attachment=...))."""
        header, oob = codec.encode_split(msg)
        if not oob:
            target.put(header)
            return
        total = sum(len(b) for b in oob)
        with self._lock:
            if len(self._scratch) != total:
                self._scratch = bytearray(total)
            view = memoryview(self._scratch)
            pos = 0
            for b in oob:
                view[pos : pos + len(b)] = b
                pos += len(b)
            target.put(self._scratch, attachment=header)


def decode_sample(model: type[Message], sample: zenoh.Sample) -> Message:
    """Raises codec.DecodeError for anything that is not a valid `model`."""
    att = sample.attachment
    payload = sample.payload.to_bytes()
    if att is None:
        return codec.decode(model, payload)
    return codec.decode(model, att.to_bytes(), payload)
