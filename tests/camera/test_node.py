"""hal.camera.node:CameraNode as a real process on a real Zenoh bus on loopback.

Acceptance: the node plays solidWhiteRight.mp4 at 15 fps and its published rate, measured by a
subscriber over 10 s, is 15 +/- 0.3 Hz.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator

import pytest

from tests.conftest import DATA, REPO, free_port
from topics.bus import ENV_BUS, Bus, BusConfig
from topics.bus.subscriber import declare_decoding
from topics.messages import CameraFrame, ModuleStatus
from topics.messages import PixelEncoding as E

VIDEO = DATA / "udacity-lanelines" / "test_videos" / "solidWhiteRight.mp4"
TOPIC = "dex/camera/front_center/frame"


@pytest.fixture
def hub() -> Iterator[tuple[Bus, str]]:
    ep = f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(listen=[ep]))
    yield bus, ep
    bus.close()


def start_node(ep: str, params: dict[str, object], name: str = "camera_fc") -> subprocess.Popen[str]:
    env = dict(os.environ)
    env[ENV_BUS] = BusConfig(connect=[ep]).to_json()
    return subprocess.Popen(
        [sys.executable, "-m", "topics.runtime", "hal.camera.node:CameraNode", "--name", name,
         "--params", json.dumps(params)],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )


def stop(proc: subprocess.Popen[str]) -> int:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            return proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
    return proc.returncode


def test_node_publishes_the_video_at_15_hz(hub) -> None:
    bus, ep = hub
    arrivals: list[tuple[float, CameraFrame]] = []
    lock = threading.Lock()

    def on_frame(_key: str, msg: CameraFrame) -> None:
        with lock:
            arrivals.append((time.monotonic(), msg))

    sub = declare_decoding(bus.session, TOPIC, CameraFrame, on_frame)
    status = bus.latest("dex/status/camera_fc", timeout=5.0, model=ModuleStatus)
    proc = start_node(ep, {"spec": f"file:{VIDEO}?fps=15&loop=1", "camera_id": "front_center",
                           "calibration_id": "front_center_6mm", "encoding": "yuyv"})
    try:
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not arrivals:
            time.sleep(0.02)
        assert arrivals, "no frame from the camera node within 20 s"
        time.sleep(1.0)  # let start-up settle, then measure 10 s
        with lock:
            t0 = arrivals[-1][0]
            first = len(arrivals) - 1
        time.sleep(10.2)
        with lock:
            window = [a for a in arrivals[first:] if a[0] - t0 <= 10.0]
        rate = (len(window) - 1) / (window[-1][0] - window[0][0])
        assert 14.7 <= rate <= 15.3, f"published {rate:.3f} Hz over 10 s"
        msgs = [m for _, m in window]
        assert all(m.encoding is E.YUYV and m.data.shape == (540, 960, 2) for m in msgs)
        assert {m.calibration_id for m in msgs} == {"front_center_6mm"}
        seqs = [m.sequence for m in msgs]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # nothing lost on the way
        st = status.get()
        assert st is not None and "published" in st.message and st.dropped.get(TOPIC) == 0
        assert stop(proc) == 0
    finally:
        stop(proc)
        sub.undeclare()


def test_node_reconnects_when_the_camera_comes_back(hub, tmp_path) -> None:
    from tests.camera.recordings import write_pngs

    bus, ep = hub
    folder = write_pngs(tmp_path / "cam", 4)
    away = tmp_path / "away"
    frames: list[float] = []
    sub = declare_decoding(bus.session, "dex/camera/side_left/frame", CameraFrame,
                           lambda _k, _m: frames.append(time.monotonic()))
    status = bus.latest("dex/status/camera_sl", timeout=5.0, model=ModuleStatus)

    def wait(pred, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if pred():
                return True
            time.sleep(0.05)
        return bool(pred())

    proc = start_node(ep, {"spec": f"images:{folder}?fps=20&loop=1", "camera_id": "side_left"},
                      name="camera_sl")
    try:
        assert wait(lambda: len(frames) >= 10, 20), "no frames from the node"
        folder.rename(away)  # unplugged
        assert wait(lambda: (st := status.get()) is not None
                    and st.message.startswith("waiting for camera") and "last error" in st.message, 10)
        n = len(frames)
        away.rename(folder)  # plugged back in
        assert wait(lambda: len(frames) >= n + 10, 10), "frames did not resume"
        assert wait(lambda: "connected; " in status.get().message and
                    "reconnects 1 " in status.get().message, 5), status.get().message
        assert stop(proc) == 0
    finally:
        stop(proc)
        sub.undeclare()


def test_bad_spec_is_refused_before_running(hub) -> None:
    _bus, ep = hub
    proc = start_node(ep, {"spec": "webcam0", "camera_id": "front_center"})
    try:
        out, _ = proc.communicate(timeout=30)
    finally:
        stop(proc)
    assert proc.returncode == 2
    assert "bad camera spec 'webcam0'" in out and "Traceback" not in out


def test_fatal_camera_error_ends_the_process_with_its_reason(hub) -> None:
    _bus, ep = hub
    proc = start_node(ep, {"spec": f"file:{VIDEO}?speed=2", "camera_id": "front_center"})
    try:
        out, _ = proc.communicate(timeout=30)
    finally:
        stop(proc)
    assert proc.returncode == 1
    assert "speed=" in out and "unknown parameter for file" in out and "Traceback" not in out
