"""The camera node's work (hal.camera.pump) on real recordings: conversion, decimation,
late reads, reconnection when the camera goes away and comes back."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

from hal.camera import SpecError, to_bgr
from hal.camera.files.timestamps import StampRow
from hal.camera.pump import CameraPump, with_fps
from hal.camera.spec import parse_spec
from tests.camera.recordings import value_of, write_avi, write_pngs
from tests.conftest import start_thread, wait_until
from topics.messages import CameraFrame
from topics.messages import PixelEncoding as E

MS = 1_000_000




def test_frames_converted_once_to_the_bus_encoding(tmp_path: Path) -> None:
    path = write_avi(tmp_path / "a.avi", 3)
    out: list[CameraFrame] = []
    pump = CameraPump(f"file:{path}?pace=0", "front_center", out.append, calibration_id="fc_6mm",
                      encoding="yuyv", source="cam")
    cam = pump.open()
    src = cam.read()  # compare with the first frame as decoded
    cam.close()
    cam = pump.open()
    msg = pump.step(cam)
    pump.close()
    assert msg is out[0] and msg is not None
    assert (msg.camera_id, msg.calibration_id, msg.source, msg.encoding) == ("front_center", "fc_6mm", "cam", E.YUYV)
    assert msg.data.shape == (48, 64, 2) and (msg.width, msg.height) == (64, 48)
    assert np.abs(to_bgr(msg.data, msg.encoding).astype(int) - src.data).max() <= 2



def test_reused_buffer_is_bytes_backed_and_each_frame_is_right_when_published(tmp_path: Path) -> None:
    path = write_avi(tmp_path / "r.avi", 4)
    plain: list[np.ndarray] = []
    ref = CameraPump(f"file:{path}?pace=0", "c", lambda m: plain.append(m.data.copy()), encoding="yuyv")
    ref.run(threading.Event())
    seen: list[np.ndarray] = []
    buffers: set[int] = set()

    def publish(msg: CameraFrame) -> None:  # copies before it returns, as Publisher.put does
        seen.append(msg.data.copy())
        buffers.add(id(msg.data))
        owner = msg.data
        while isinstance(owner, (np.ndarray, memoryview)):  # the memory under the array
            owner = owner.base if isinstance(owner, np.ndarray) else owner.obj
        assert isinstance(owner, bytearray)  # what the bus copies straight into shared memory

    pump = CameraPump(f"file:{path}?pace=0", "c", publish, encoding="yuyv", reuse_buffer=True)
    pump.run(threading.Event())
    assert len(seen) == 4 and all(np.array_equal(a, b) for a, b in zip(seen, plain, strict=True))
    assert len(buffers) == 1  # one array, converted into frame after frame
    assert [value_of(to_bgr(a, "yuyv")) for a in seen] == [0, 1, 2, 3]

def test_decimation_to_the_node_rate(tmp_path: Path) -> None:
    rows = [StampRow(i, 10**9 + round(i * 1e9 / 30)) for i in range(30)]
    folder = write_pngs(tmp_path / "f", 30, rows=rows)
    out: list[CameraFrame] = []
    pump = CameraPump(f"images:{folder}?stamps=recorded&pace=0", "c", out.append, encoding="bgr8", fps=10)
    pump.run(threading.Event())  # to the end of the recording
    assert pump.stats.finished and pump.stats.frames == 30
    assert [value_of(m.data) for m in out] == list(range(0, 30, 3))
    assert pump.stats.decimated == 20 and pump.stats.dropped == 0


def test_device_gaps_are_counted_as_dropped(tmp_path: Path) -> None:
    rows = [StampRow(s, 10**9 + s * 66 * MS) for s in (0, 1, 4, 5, 9)]
    folder = write_pngs(tmp_path / "g", 5, rows=rows)
    pump = CameraPump(f"images:{folder}?pace=0", "c", lambda m: None)
    pump.run(threading.Event())
    assert pump.stats.dropped == 2 + 3 and pump.stats.published == 5


def test_a_stalled_reader_counts_late_reads_and_loses_nothing(tmp_path: Path) -> None:
    path = write_avi(tmp_path / "s.avi", 12)
    seen: list[int] = []

    def slow_once(msg: CameraFrame) -> None:
        seen.append(msg.sequence)
        if msg.sequence == 4:
            time.sleep(0.35)  # a consumer that stalls for five frame periods

    pump = CameraPump(f"file:{path}?fps=15", "c", slow_once)
    pump.run(threading.Event())
    assert seen == list(range(12))  # late, but nothing lost and no burst
    assert pump.stats.late >= 1


def test_reconnects_when_the_camera_comes_back(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "cam", 5)
    away = tmp_path / "away"
    out: list[CameraFrame] = []
    pump = CameraPump(f"images:{folder}?fps=30&loop=1", "c", out.append)
    th, stop = start_thread(pump.run)
    try:
        assert wait_until(lambda: len(out) >= 5, 5)
        folder.rename(away)  # the camera is unplugged
        assert wait_until(lambda: not pump.stats.connected and pump.stats.last_error, 5)
        n_gone = len(out)
        time.sleep(0.5)
        assert len(out) == n_gone  # nothing while it is gone
        away.rename(folder)  # and plugged back in
        assert wait_until(lambda: len(out) >= n_gone + 5, 10)
        assert pump.stats.reconnects == 1 and pump.stats.connected and pump.stats.retries >= 1
        assert "disappeared" in pump.stats.last_error or "no image files" in pump.stats.last_error
    finally:
        stop.set()
        th.join(timeout=5)
    assert not th.is_alive()


def test_fatal_errors_end_the_pump() -> None:
    pump = CameraPump("file:/tmp/x.avi?speed=2", "c", lambda m: None)
    with pytest.raises(SpecError, match="speed="):
        pump.run(threading.Event())


def test_node_fps_is_asked_of_devices_only() -> None:
    assert with_fps(parse_spec("v4l2:/dev/video0"), 15).query == {"fps": "15"}
    assert with_fps(parse_spec("v4l2:/dev/video0?fps=30"), 15).query == {"fps": "30"}
    assert with_fps(parse_spec("file:a.avi"), 15).query == {}


def test_a_recording_slower_than_the_read_timeout_plays_on_instead_of_starting_over(
        tmp_path: Path) -> None:
    # A read that times out on a recording means its next frame is not due yet. Taking it for
    # a lost camera reopened the recording, so a 2 fps file with a 0.1 s read timeout published
    # frame 0 over and over.
    path = write_avi(tmp_path / "slow.avi", 4)
    out: list[CameraFrame] = []
    pump = CameraPump(f"file:{path}?fps=4", "c", out.append, encoding="bgr8", read_timeout_s=0.05)
    t, stop = start_thread(pump.run)
    try:
        assert wait_until(lambda: len(out) >= 3, 20)
    finally:
        stop.set()
        t.join(timeout=10)
    values = [value_of(to_bgr(m.data, m.encoding)) for m in out[:3]]
    assert values == sorted(set(values)), values  # frames 0, 1, 2: never frame 0 again
    assert pump.stats.reconnects == 0 and pump.stats.retries == 0
