"""Faults in the camera's input that must never end the node: odd-width frames for YUV 4:2:2,
undecodable images in a folder, video files that cannot be decoded (yet), recordings cut short;
and the node's state while it has no camera. Real files, real CameraPump, real node processes
on a loopback bus."""

from __future__ import annotations

import re
import threading
import time
from pathlib import Path

import cv2
import numpy as np

from hal.camera import to_bgr
from hal.camera.pump import CameraPump
from tests.camera.recordings import value_of, write_avi, write_pngs
from tests.camera.test_node import start_node, stop
from tests.conftest import start_thread, wait_until
from topics.bus.subscriber import declare_decoding
from topics.messages import CameraFrame, ModuleState, ModuleStatus
from topics.messages import PixelEncoding as E


def decodable_frames(path: Path) -> int:
    cap = cv2.VideoCapture(str(path), cv2.CAP_FFMPEG)
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    return n


def truncated_avi(tmp_path: Path, n: int = 60) -> tuple[Path, int]:
    """An MJPG .avi cut in half: its header still says n frames, fewer decode."""
    full = write_avi(tmp_path / "full.avi", n)
    cut = tmp_path / "cut.avi"
    data = full.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    good = decodable_frames(cut)
    cap = cv2.VideoCapture(str(cut), cv2.CAP_FFMPEG)
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == n and 0 < good < n
    cap.release()
    return cut, good


# ---- odd widths ------------------------------------------------------------------------------
def test_odd_width_frames_are_cropped_to_an_even_width_for_yuv422(tmp_path: Path) -> None:
    folder = tmp_path / "odd"
    folder.mkdir()
    for i in range(3):
        cv2.imwrite(str(folder / f"{i:03d}.png"), np.full((481, 641, 3), 40 + 60 * i, np.uint8))
    for enc in ("yuyv", "uyvy"):
        out: list[CameraFrame] = []
        pump = CameraPump(f"images:{folder}?fps=30&pace=0", "c", out.append, encoding=enc,
                          reuse_buffer=True)
        pump.run(threading.Event())
        assert pump.stats.finished and pump.stats.published == 3 and pump.stats.cropped == 3
        assert [(m.width, m.height, m.data.shape) for m in out] == [(640, 481, (481, 640, 2))] * 3
        assert abs(int(to_bgr(out[-1].data, enc).mean()) - 160) <= 2
    # Other encodings keep the odd width.
    out = []
    pump = CameraPump(f"images:{folder}?fps=30&pace=0", "c", out.append, encoding="bgr8")
    pump.run(threading.Event())
    assert out[0].width == 641 and pump.stats.cropped == 0


# ---- undecodable images ----------------------------------------------------------------------
def test_undecodable_images_in_a_folder_are_skipped_and_counted(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "f", 6)
    cut = folder / "frame_0002.png"
    cut.write_bytes(cut.read_bytes()[: cut.stat().st_size // 2])  # truncated PNG
    (folder / "frame_0004.png").write_text("not an image\n")
    out: list[CameraFrame] = []
    pump = CameraPump(f"images:{folder}?fps=50", "c", out.append, encoding="bgr8")
    pump.run(threading.Event())
    assert pump.stats.finished
    assert [value_of(m.data) for m in out] == [0, 1, 3, 5]
    assert [m.sequence for m in out] == [0, 1, 3, 5]
    assert pump.stats.bad == 2 and pump.stats.dropped == 0 and pump.stats.late == 0
    assert "frame_0004.png" in pump.stats.last_bad and "bad 2 " in pump.stats.summary()


def test_a_folder_where_nothing_decodes_is_retried_until_it_does(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "f", 3)
    good = {p: p.read_bytes() for p in folder.iterdir()}
    for p in good:
        p.write_text("still being copied")
    out: list[CameraFrame] = []
    pump = CameraPump(f"images:{folder}?fps=30&loop=1", "c", out.append)
    th, stop_ev = start_thread(pump.run)
    try:
        assert wait_until(lambda: pump.stats.retries >= 2, 10)
        assert not out and "decodes" in pump.stats.last_error and th.is_alive()
        for p, data in good.items():
            p.write_bytes(data)
        assert wait_until(lambda: len(out) >= 5, 10)
        assert pump.stats.connected
    finally:
        stop_ev.set()
        th.join(timeout=5)
    assert not th.is_alive()


# ---- video files -----------------------------------------------------------------------------
def test_a_video_file_that_does_not_decode_yet_is_retried(tmp_path: Path) -> None:
    path = tmp_path / "rec.avi"
    path.write_bytes(b"RIFF\x00\x00")  # a header still being written
    out: list[CameraFrame] = []
    pump = CameraPump(f"file:{path}?fps=30&loop=1", "c", out.append)
    th, stop_ev = start_thread(pump.run)
    try:
        assert wait_until(lambda: pump.stats.retries >= 2, 10)
        assert "cannot decode" in pump.stats.last_error and th.is_alive()
        write_avi(tmp_path / "done.avi", 5).rename(path)
        assert wait_until(lambda: len(out) >= 5, 10)
    finally:
        stop_ev.set()
        th.join(timeout=5)
    assert not th.is_alive()


def test_a_video_file_replaced_by_garbage_while_playing_is_retried(tmp_path: Path) -> None:
    path = write_avi(tmp_path / "rec.avi", 30)
    out: list[CameraFrame] = []
    pump = CameraPump(f"file:{path}?fps=60&loop=1", "c", out.append)
    th, stop_ev = start_thread(pump.run)
    try:
        assert wait_until(lambda: len(out) >= 3, 10)
        size = path.stat().st_size
        with path.open("r+b") as f:  # in place: the open capture reads the garbage
            f.write(np.random.default_rng(1).integers(0, 256, size, np.uint8).tobytes())
        assert wait_until(lambda: pump.stats.retries >= 2, 10), pump.stats.summary()
        assert "cannot decode" in pump.stats.last_error and th.is_alive()
    finally:
        stop_ev.set()
        th.join(timeout=5)
    assert not th.is_alive()


def test_a_truncated_recording_ends_where_its_frames_end(tmp_path: Path) -> None:
    cut, good = truncated_avi(tmp_path)
    out: list[CameraFrame] = []
    pump = CameraPump(f"file:{cut}?pace=0", "c", out.append, encoding="bgr8")
    th, stop_ev = start_thread(pump.run)
    th.join(timeout=20)
    stop_ev.set()
    assert not th.is_alive(), "the truncated recording played on"
    assert pump.stats.finished and pump.stats.reconnects == 0 and pump.stats.retries == 0
    assert [m.sequence for m in out] == list(range(good))
    assert f"recording ends at frame {good} of 60: cannot decode frame {good}" in pump.stats.last_error


def test_a_truncated_recording_loops_over_the_frames_it_has(tmp_path: Path) -> None:
    cut, good = truncated_avi(tmp_path)
    out: list[CameraFrame] = []
    pump = CameraPump(f"file:{cut}?pace=0&loop=1", "c", out.append, encoding="bgr8")
    th, stop_ev = start_thread(pump.run)
    try:
        assert wait_until(lambda: len(out) >= 2 * good + 5, 20)
    finally:
        stop_ev.set()
        th.join(timeout=5)
    seqs = [m.sequence for m in out]
    assert seqs == list(range(len(seqs)))  # numbers keep rising across loops, nothing lost
    assert [value_of(m.data) for m in out[: 2 * good + 5]] == [i % good % 31 for i in range(2 * good + 5)]
    assert pump.stats.reconnects == 0 and pump.stats.retries == 0


# ---- the node --------------------------------------------------------------------------------
def test_node_is_degraded_while_it_has_no_camera(hub, tmp_path: Path) -> None:
    bus, ep = hub
    folder = tmp_path / "cam"
    frames: list[CameraFrame] = []
    sub = declare_decoding(bus.session, "dex/camera/side_right/frame", CameraFrame,
                           lambda _k, m: frames.append(m))
    status = bus.latest("dex/status/camera_sr", timeout=5.0, model=ModuleStatus)
    proc = start_node(ep, {"spec": f"images:{folder}?fps=20&loop=1", "camera_id": "side_right"},
                      name="camera_sr")
    try:
        assert wait_until(lambda: (st := status.get()) is not None
                          and st.message.startswith("waiting for camera"), 20)
        assert status.get().state is ModuleState.DEGRADED
        write_pngs(folder, 3)  # the camera appears
        assert wait_until(lambda: len(frames) >= 5, 10)
        assert wait_until(lambda: (st := status.get()) is not None
                          and st.message.startswith("connected") and st.state is ModuleState.RUNNING, 5)
        assert proc.poll() is None
        assert stop(proc) == 0
    finally:
        stop(proc)
        sub.undeclare()


def test_node_survives_odd_widths_and_broken_files(hub, tmp_path: Path) -> None:
    bus, ep = hub
    folder = tmp_path / "odd"
    folder.mkdir()
    for i in range(4):
        cv2.imwrite(str(folder / f"{i:03d}.png"), np.full((481, 641, 3), 50 + 40 * i, np.uint8))
    cut = folder / "002.png"
    cut.write_bytes(cut.read_bytes()[: cut.stat().st_size // 2])
    junk = tmp_path / "junk.avi"
    junk.write_bytes(np.random.default_rng(2).integers(0, 256, 5000, np.uint8).tobytes())
    frames: list[CameraFrame] = []
    sub = declare_decoding(bus.session, "dex/camera/odd/frame", CameraFrame,
                           lambda _k, m: frames.append(m))
    st_odd = bus.latest("dex/status/camera_odd", timeout=5.0, model=ModuleStatus)
    st_junk = bus.latest("dex/status/camera_junk", timeout=5.0, model=ModuleStatus)
    odd = start_node(ep, {"spec": f"images:{folder}?fps=20&loop=1", "camera_id": "odd",
                          "encoding": "yuyv"}, name="camera_odd")
    bad = start_node(ep, {"spec": f"file:{junk}?fps=15", "camera_id": "junk"}, name="camera_junk")
    try:
        assert wait_until(lambda: len(frames) >= 10, 20), "no frames from the odd-width folder"
        assert {(m.width, m.height, m.encoding) for m in frames} == {(640, 481, E.YUYV)}
        assert wait_until(lambda: (st := st_odd.get()) is not None and re.search(r"bad [1-9]", st.message)
                          and "cropped" in st.message and "002.png" in st.message, 10)
        assert wait_until(lambda: (st := st_junk.get()) is not None
                          and "cannot decode" in st.message, 20)
        assert st_junk.get().state is ModuleState.DEGRADED
        time.sleep(1.0)
        assert odd.poll() is None and bad.poll() is None
        assert stop(odd) == 0 and stop(bad) == 0
    finally:
        stop(odd)
        stop(bad)
        sub.undeclare()
