"""Turning a Zenoh sample into a message, and a message into a Zenoh put.

Big arrays (camera frames) go out of band: the pixels are the payload, in Zenoh shared memory
when it is on, and the small msgpack header rides as the sample's attachment
(notes/zenoh.md "Shared memory": explicit SHM had 0.58x the latency of the implicit path).
A sample with no attachment is a plain self-contained payload.
"""

from __future__ import annotations

import threading
from typing import Any

import zenoh

from topics import codec
from topics.messages import Message

try:  # the SHM API is marked unstable in zenoh-python: degrade to plain bytes without it
    from zenoh import shm as _shm
except ImportError:  # pragma: no cover - depends on the zenoh build
    _shm = None


class ShmPool:
    """One SHM provider per process, created on first use."""

    _provider: Any = None
    _lock = threading.Lock()
    SIZE = 64 * 1024 * 1024  # room for ~70 VGA BGR frames in flight

    @classmethod
    def provider(cls) -> Any:
        if _shm is None:
            return None
        with cls._lock:
            if cls._provider is None:
                cls._provider = _shm.ShmProvider.default_backend(cls.SIZE)
            return cls._provider


class Encoder:
    """Encodes messages of one publisher; holds a scratch buffer so big puts copy once."""

    def __init__(self, use_shm: bool) -> None:
        self.use_shm = use_shm and _shm is not None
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
            payload: Any = self._scratch
            if self.use_shm:
                provider = ShmPool.provider()
                buf = provider.alloc(total, _shm.BlockOn(_shm.GarbageCollect()))
                buf[0:total] = self._scratch
                payload = buf
            else:
                payload = bytes(self._scratch)
            target.put(payload, attachment=header)


def decode_sample(model: type[Message], sample: zenoh.Sample) -> Message:
    """Raises codec.DecodeError for anything that is not a valid `model`."""
    att = sample.attachment
    payload = sample.payload.to_bytes()
    if att is None:
        return codec.decode(model, payload)
    return codec.decode(model, att.to_bytes(), payload)
