"""Frame pixels into shared memory: which buffers skip the scratch copy, and a full pool."""

from __future__ import annotations

import numpy as np
import pytest
import zenoh.shm

from topics import codec
from topics.bus import wire
from topics.messages import CameraFrame


def frame(data: np.ndarray) -> CameraFrame:
    h, w = data.shape[:2]
    return CameraFrame(stamp=1, camera_id="t", encoding="yuyv", width=w, height=h, data=data)


def pixels(msg: CameraFrame) -> list:
    return codec.encode_split(msg)[1]


def test_pixels_backed_by_bytes_go_without_a_copy() -> None:
    received = bytes(range(256)) * (480 * 640 * 2 // 256)  # as a reader's to_bytes() gives it
    msg = codec.decode(CameraFrame, codec.encode_split(frame(
        np.frombuffer(received, np.uint8).reshape(480, 640, 2)))[0], received)
    assert wire._backing_bytes(pixels(msg)[0]) is received
    buf = wire.frame_buffer((480, 640, 2))
    owner = wire._backing_bytes(pixels(frame(buf))[0])
    assert buf.flags.writeable and isinstance(owner, bytearray) and len(owner) == buf.nbytes
    buf[0, 0, 0] = 7
    assert owner[0] == 7  # the very memory the producer fills


def test_other_pixels_are_not_taken_for_their_owner() -> None:
    plain = np.zeros((480, 640, 2), np.uint8)
    assert wire._backing_bytes(pixels(frame(plain))[0]) is None
    bigger = np.frombuffer(bytes(480 * 640 * 2 + 64), np.uint8)[64:].reshape(480, 640, 2)
    assert wire._backing_bytes(pixels(frame(bigger))[0]) is None  # a view inside more bytes


def test_payload_is_shared_memory_and_falls_back_to_bytes_when_the_pool_is_full(
        monkeypatch: pytest.MonkeyPatch) -> None:
    small = zenoh.shm.ShmProvider.default_backend(1024 * 1024)
    monkeypatch.setattr(wire, "_pool", [small, zenoh.shm.GarbageCollect()])
    data = np.arange(480 * 640 * 2, dtype=np.uint32).astype(np.uint8).reshape(480, 640, 2)
    enc = wire.Encoder()
    held = enc._payload(pixels(frame(data)))
    assert isinstance(held, zenoh.shm.ZShmMut)
    again = enc._payload(pixels(frame(data)))  # the pool holds one frame, and it is still held
    assert isinstance(again, (bytes, bytearray)) and bytes(again) == data.tobytes()
    assert bytes(held) == data.tobytes()
    assert isinstance(wire.Encoder(shm=False)._payload(pixels(frame(data))), bytearray)
