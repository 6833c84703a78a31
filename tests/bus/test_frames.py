"""Camera frames between processes: through shared memory and through plain bytes."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from tests.conftest import free_port
from topics.bus import Bus, BusConfig


@pytest.mark.parametrize("shm, reader_shm", [(1, 1), (0, 0), (1, 0)])
def test_frames_cross_processes_bit_exact(peer, shm: int, reader_shm: int) -> None:
    """(1, 0): the publisher puts shared-memory buffers, the reader's link has no SHM."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(listen=[ep], shm=bool(reader_shm)))
    try:
        sub = bus.subscriber("dex/camera/test/frame", maxlen=100)
        p = peer("frames", "--connect", ep, "--count", "30", "--rate", "60", "--shm", str(shm),
                 "--key", "dex/camera/test/frame")
        p.wait_for("ready")

        async def collect() -> list:
            got = []
            while (m := await sub.next(timeout=3.0)) is not None:
                got.append(m)
            return got

        frames = asyncio.run(collect())
        assert frames, "no frame arrived"
        rng = np.random.default_rng(7)
        want = {}
        for i in range(30):
            d = rng.integers(0, 256, (480, 640, 2), dtype=np.uint8)
            d[0, 0, 0] = i % 256
            want[i] = d
        for f in frames:
            assert f.data.shape == (480, 640, 2)
            assert np.array_equal(f.data, want[f.sequence])
    finally:
        bus.close()


def test_frame_subscriber_keeps_only_newest() -> None:
    bus = Bus(BusConfig(listen=[f"tcp/127.0.0.1:{free_port()}"]))
    try:
        sub = bus.subscriber("dex/camera/x/frame")  # registry: latest_only -> maxlen 1
        pub = bus.publisher("dex/camera/x/frame")
        from topics.messages import CameraFrame

        for i in range(5):
            pub.put(CameraFrame(stamp=i, camera_id="x", encoding="mono8", width=4, height=2,
                                sequence=i, data=np.zeros((2, 4), np.uint8)))

        async def first():
            await asyncio.sleep(0.3)
            return await sub.next(timeout=1.0)

        m = asyncio.run(first())
        assert m is not None and m.sequence == 4 and sub.dropped == 4
    finally:
        bus.close()
