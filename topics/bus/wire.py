"""Turning a Zenoh sample into a message, and a message into a Zenoh put.

Big arrays (camera frames) go out of band: the pixels are the payload and the small msgpack
header rides as the sample's attachment, so a reader validates the header, not the pixels
(notes/zenoh.md "Codec costs").

The pixels go into an explicit Zenoh shared-memory buffer (`zenoh.shm`), one copy. zenoh-python
1.10 fills such a buffer only from `bytes`/`bytearray` (no buffer protocol on `ZShmMut` or
`ZBytes`), so:
- an array whose memory is a `bytes`/`bytearray` (a received frame passed on, or a producer
  that fills a `frame_buffer()`) is copied straight into shared memory;
- any other array is copied into a scratch `bytearray` first, which costs as much as Zenoh's
  own implicit path (its `put(bytearray)` copies twice as well).
The reader copies the pixels out once (`ZBytes.to_bytes()`; there is no zero-copy view either).
Without a pool (`shm=False`, or the pool is full because readers still hold frames) the payload
is put as plain bytes: Zenoh still uses its implicit shared memory on one host when enabled.

A sample with no attachment is a plain self-contained payload.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import zenoh

from topics import codec
from topics.messages import Message

#: Shared-memory pool of one process, shared by its frame publishers (about 35 VGA BGR frames).
SHM_POOL_BYTES = 32 * 1024 * 1024

_pool_lock = threading.Lock()
_pool: list[Any] = []  # [provider, policy] once made; [None, None] if this zenoh has no SHM


def _shm_pool() -> tuple[Any, Any]:
    with _pool_lock:
        if not _pool:
            try:
                import zenoh.shm as zshm

                # Collect freed chunks when the pool looks full, but never block the publisher:
                # a full pool falls back to a plain put.
                _pool.extend([zshm.ShmProvider.default_backend(SHM_POOL_BYTES),
                              zshm.GarbageCollect()])
            except Exception:  # noqa: BLE001 - a zenoh built without SHM, or no /dev/shm
                _pool.extend([None, None])
        return _pool[0], _pool[1]


def frame_buffer(shape: tuple[int, ...], dtype: Any = np.uint8) -> np.ndarray:
    """A writable array whose memory is a `bytearray`: a frame built in it goes to shared memory
    without the scratch copy (e.g. `cv2.cvtColor(src, code, dst=frame_buffer(...))`)."""
    dt = np.dtype(dtype)
    n = int(np.prod(shape, dtype=np.int64)) * dt.itemsize
    return np.frombuffer(bytearray(n), dtype=dt).reshape(shape)


def _backing_bytes(buf: Any) -> bytes | bytearray | None:
    """The bytes/bytearray that is exactly this buffer's memory, if there is one."""
    if isinstance(buf, (bytes, bytearray)):
        return buf
    if not isinstance(buf, memoryview):
        return None
    owner = buf.obj
    while isinstance(owner, np.ndarray) and owner.base is not None:
        owner = owner.base
    if isinstance(owner, memoryview):
        owner = owner.obj
    # A C-contiguous view as long as its whole owner can only be all of it.
    if isinstance(owner, (bytes, bytearray)) and len(owner) == buf.nbytes:
        return owner
    return None


class Encoder:
    """Encodes messages of one publisher; out-of-band buffers go to shared memory."""

    def __init__(self, shm: bool = True) -> None:
        self._scratch = bytearray()
        self._lock = threading.Lock()
        self._shm = shm

    def put(self, target: Any, msg: Message) -> None:
        """`target` is a zenoh.Publisher (put(payload, attachment=...))."""
        header, oob = codec.encode_split(msg)
        if not oob:
            target.put(header)
            return
        with self._lock:
            target.put(self._payload(oob), attachment=header)

    def _payload(self, oob: list[Any]) -> Any:
        src = _backing_bytes(oob[0]) if len(oob) == 1 else None
        if src is None:
            total = sum(len(b) for b in oob)
            if len(self._scratch) != total:
                self._scratch = bytearray(total)
            view = memoryview(self._scratch)
            pos = 0
            for b in oob:
                view[pos : pos + len(b)] = b
                pos += len(b)
            src = self._scratch
        if not self._shm:
            return src
        provider, policy = _shm_pool()
        if provider is None:
            return src
        try:
            # Reclaim the chunks readers have released before allocating, so the next frame
            # reuses memory that is still in cache instead of walking the whole pool (measured
            # 1.78x -> 1.40x pyzmq's p50 in one interleaved run, docs/bus.md).
            provider.garbage_collect()
            shm = provider.alloc(len(src), policy)
        except Exception:  # noqa: BLE001 - pool full: plain bytes, nothing is dropped
            return src
        shm[0 : len(src)] = src
        return shm


def decode_sample(model: type[Message], sample: zenoh.Sample) -> Message:
    """Raises codec.DecodeError for anything that is not a valid `model`."""
    att = sample.attachment
    payload = sample.payload.to_bytes()
    if att is None:
        return codec.decode(model, payload)
    return codec.decode(model, att.to_bytes(), payload)
