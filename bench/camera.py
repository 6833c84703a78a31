"""Benchmark of the camera node (hal.camera): prints one JSON object.

1. Publishing: five 640x480 cameras at 15 Hz, each a `hal.camera.node:CameraNode` process
   playing an MJPG file and publishing YUV 4:2:2 on a loopback Zenoh bus (with a subscriber),
   against five plain processes doing only `cv2.VideoCapture.read` + `cvtColor(BGR->YUYV)` on the
   same schedule. Cost per frame = process CPU time / frames, measured over the same window
   after start-up; the figure is node / plain (goal <= 1.3).
   Also: the same minus the fixed cost of an idle node process (Zenoh runtime, status), and the
   node's per-frame work (CameraPump.step) against read + cvtColor in one process, unpaced.
   And where a node's CPU goes: per thread group (python, zenoh, shm_watchdog), CPU ms and
   wake-ups a frame, for the node and the plain processes (on this VM a wake-up costs ~40 us).
2. Conversion: `to_bgr` of a 640x480 YUYV frame against `cv2.cvtColor(COLOR_YUV2BGR_YUYV)`, and
   `from_bgr` against `cvtColor(COLOR_BGR2YUV_YUYV)`, interleaved in the same run.

    python bench/camera.py [--seconds 8] [--cameras 5]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import psutil

REPO = Path(__file__).resolve().parents[1]
SOURCE = REPO.parent / "shared" / "data" / "udacity-lanelines" / "test_videos" / "solidWhiteRight.mp4"
FPS = 15.0


def make_video(path: Path, n: int = 90) -> Path:
    """A 640x480 MJPG .avi cut from the shared highway video (DEXTER's camera size)."""
    cap = cv2.VideoCapture(str(SOURCE), cv2.CAP_FFMPEG)
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), FPS, (640, 480))
    for _ in range(n):
        ok, img = cap.read()
        if not ok:
            break
        out.write(cv2.resize(img, (640, 480), interpolation=cv2.INTER_AREA))
    cap.release()
    out.release()
    return path


def plain_loop(path: str) -> None:
    """The baseline camera: read, convert to YUYV, on an absolute 15 Hz schedule; no bus."""
    period = 1.0 / FPS
    cv2.setNumThreads(1)  # as the camera node does
    cap = cv2.VideoCapture(path, cv2.CAP_FFMPEG)
    t0 = time.monotonic()
    k = 0
    while True:
        ok, img = cap.read()
        if not ok:
            cap.release()
            cap = cv2.VideoCapture(path, cv2.CAP_FFMPEG)
            continue
        cv2.cvtColor(img, cv2.COLOR_BGR2YUV_YUYV)
        k += 1
        os.write(1, b"%d\n" % k)
        delay = t0 + k * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)


#: Thread names (comm) of Zenoh's runtime workers and of its shared-memory watchdogs.
ZENOH_THREADS = ("app-", "acc-", "tx-", "rx-", "net-")
SHM_THREADS = ("Watchdog",)


def thread_times(pid: int) -> dict[str, tuple[str, float, int]]:
    """tid -> (group, CPU s, context switches) of a process's live threads, from /proc.

    group: "zenoh" (tokio workers), "shm_watchdog", or "python" (main, capture and decoder
    threads). schedstat counts CPU in ns, finer than the 10 ms ticks of psutil's cpu_times.
    """
    out: dict[str, tuple[str, float, int]] = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        task = Path(f"/proc/{pid}/task/{tid}")
        try:
            name = (task / "comm").read_text().strip()
            cpu_ns = int((task / "schedstat").read_text().split()[0])
            switches = sum(int(line.split()[1]) for line in (task / "status").read_text().splitlines()
                           if line.startswith(("voluntary_ctxt", "nonvoluntary_ctxt")))
        except (OSError, ValueError, IndexError):
            continue  # the thread ended meanwhile
        group = ("zenoh" if name.startswith(ZENOH_THREADS) else
                 "shm_watchdog" if name.startswith(SHM_THREADS) else "python")
        out[tid] = (group, cpu_ns / 1e9, switches)
    return out


def split_per_frame(before: list[dict], after: list[dict], frames: int) -> dict[str, dict[str, float]]:
    """CPU ms and wake-ups (context switches) a frame, by thread group, over threads alive at
    both ends of the window (threads that came and went in it are left out)."""
    cpu: dict[str, float] = {}
    wakes: dict[str, int] = {}
    for b, a in zip(before, after, strict=True):
        for tid, (group, c1, w1) in a.items():
            if tid in b:
                cpu[group] = cpu.get(group, 0.0) + c1 - b[tid][1]
                wakes[group] = wakes.get(group, 0) + w1 - b[tid][2]
    return {"cpu_ms": {g: round(v / frames * 1e3, 3) for g, v in sorted(cpu.items())},
            "wakeups": {g: round(v / frames, 2) for g, v in sorted(wakes.items())}}


def stop_all(procs: list[subprocess.Popen]) -> None:
    """SIGTERM every process, then wait for each, killing any still alive after 10 s."""
    for p in procs:
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()


def _cpu(procs: list[psutil.Process]) -> float:
    total = 0.0
    for p in procs:
        t = p.cpu_times()
        total += t.user + t.system
    return total


def run_publishers(video: Path, cameras: int, seconds: float, warmup: float) -> dict[str, float]:
    from tests.conftest import free_port
    from topics.bus import ENV_BUS, Bus, BusConfig
    from topics.bus.subscriber import declare_decoding
    from topics.messages import CameraFrame

    ep = f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(listen=[ep]))
    counts: dict[str, int] = {}
    lock = threading.Lock()

    def on_frame(key: str, _msg: CameraFrame) -> None:
        with lock:
            counts[key] = counts.get(key, 0) + 1

    sub = declare_decoding(bus.session, "dex/camera/*/frame", CameraFrame, on_frame)
    env = dict(os.environ, **{ENV_BUS: BusConfig(connect=[ep]).to_json()})
    nodes = [
        subprocess.Popen(
            [sys.executable, "-m", "topics.runtime", "hal.camera.node:CameraNode", "--name", f"cam{i}",
             "--log-level", "WARNING", "--params",
             json.dumps({"spec": f"file:{video}?fps={FPS:g}&loop=1", "camera_id": f"cam{i}", "encoding": "yuyv"})],
            cwd=REPO, env=env, stdout=subprocess.DEVNULL,
        )
        for i in range(cameras)
    ]
    # A node with no camera (it keeps looking for a file that is not there): the fixed cost of
    # a module process (Zenoh runtime, 1 Hz status), which frames do not cause.
    idle = subprocess.Popen(
        [sys.executable, "-m", "topics.runtime", "hal.camera.node:CameraNode", "--name", "idle",
         "--log-level", "ERROR", "--params",
         json.dumps({"spec": f"file:{video}.missing", "camera_id": "idle"})],
        cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    plain = [
        subprocess.Popen([sys.executable, __file__, "--plain", str(video)], cwd=REPO, stdout=subprocess.PIPE, text=True)
        for _ in range(cameras)
    ]
    plain_frames = [0] * cameras

    def follow(i: int) -> None:
        assert plain[i].stdout is not None
        for line in plain[i].stdout:
            plain_frames[i] = int(line)

    for i in range(cameras):
        threading.Thread(target=follow, args=(i,), daemon=True).start()
    try:
        node_ps = [psutil.Process(p.pid) for p in nodes]
        plain_ps = [psutil.Process(p.pid) for p in plain]
        idle_ps = [psutil.Process(idle.pid)]
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and (len(counts) < cameras or min(plain_frames) == 0):
            time.sleep(0.1)
        time.sleep(warmup)
        with lock:
            n0 = sum(counts.values())
        p0 = sum(plain_frames)
        c_node0, c_plain0, c_idle0, t0 = _cpu(node_ps), _cpu(plain_ps), _cpu(idle_ps), time.monotonic()
        thr_node0, thr_plain0 = [thread_times(p.pid) for p in nodes], [thread_times(p.pid) for p in plain]
        time.sleep(seconds)
        with lock:
            n1 = sum(counts.values())
        p1 = sum(plain_frames)
        c_node1, c_plain1, c_idle1, t1 = _cpu(node_ps), _cpu(plain_ps), _cpu(idle_ps), time.monotonic()
        thr_node1, thr_plain1 = [thread_times(p.pid) for p in nodes], [thread_times(p.pid) for p in plain]
    finally:
        stop_all([*nodes, *plain, idle])
        sub.undeclare()
        bus.close()
    frames = max(1, n1 - n0)
    node_ms = (c_node1 - c_node0) / frames * 1e3
    idle_ms_per_s = (c_idle1 - c_idle0) / (t1 - t0) * 1e3
    marginal_ms = ((c_node1 - c_node0) - cameras * (c_idle1 - c_idle0)) / frames * 1e3
    plain_count = max(1, p1 - p0)
    plain_ms = (c_plain1 - c_plain0) / plain_count * 1e3
    return {
        "cameras": cameras,
        "window_s": round(t1 - t0, 2),
        "node_rate_hz_per_camera": round((n1 - n0) / (t1 - t0) / cameras, 2),
        "plain_rate_hz_per_camera": round(plain_count / (t1 - t0) / cameras, 2),
        "node_ms_per_frame": round(node_ms, 3),
        "plain_read_cvtcolor_ms_per_frame": round(plain_ms, 3),
        "node_vs_plain": round(node_ms / plain_ms, 3),
        "idle_node_cpu_ms_per_s": round(idle_ms_per_s, 2),
        "node_marginal_ms_per_frame": round(marginal_ms, 3),
        "node_marginal_vs_plain": round(marginal_ms / plain_ms, 3),
        "node_threads_per_frame": split_per_frame(thr_node0, thr_node1, frames),
        "plain_threads_per_frame": split_per_frame(thr_plain0, thr_plain1, plain_count),
    }


def run_inprocess(video: Path, rounds: int = 10, frames: int = 60) -> dict[str, float]:
    """The node's per-frame work (CameraPump.step: read, convert, message, publish on a bus with
    SHM) against plain read + cvtColor, interleaved in this one process, unpaced; and the same
    step with the bus put left out, which is the camera code's own share."""
    from hal.camera.pump import CameraPump
    from topics.bus import Bus, BusConfig

    cv2.setNumThreads(1)
    bus = Bus(BusConfig(listen=["tcp/127.0.0.1:0"]))
    try:
        pub = bus.publisher("dex/camera/bench/frame")
        # As the node runs it: converting into one reused bytes-backed buffer.
        pump = CameraPump(f"file:{video}?pace=0&loop=1", "bench", pub.put, encoding="yuyv",
                          reuse_buffer=True)
        cam = pump.open()
        bare = CameraPump(f"file:{video}?pace=0&loop=1", "bench", lambda _m: None, encoding="yuyv",
                          reuse_buffer=True)
        bare_cam = bare.open()
        cap = cv2.VideoCapture(str(video), cv2.CAP_FFMPEG)

        def plain() -> None:
            ok, img = cap.read()
            if not ok:
                cap.open(str(video), cv2.CAP_FFMPEG)
                ok, img = cap.read()
            cv2.cvtColor(img, cv2.COLOR_BGR2YUV_YUYV)

        cases = {"bus": lambda: pump.step(cam), "nobus": lambda: bare.step(bare_cam), "plain": plain}
        times: dict[str, list[float]] = {k: [] for k in cases}
        for _ in range(rounds):
            for name, fn in cases.items():
                t = time.process_time()
                for _ in range(frames):
                    fn()
                times[name].append((time.process_time() - t) / frames)
        pump.close()
        bare.close()
        cap.release()
    finally:
        bus.close()
    med = {k: float(np.median(v)) for k, v in times.items()}
    return {"pump_step_ms": round(med["bus"] * 1e3, 3),
            "pump_step_without_bus_put_ms": round(med["nobus"] * 1e3, 3),
            "plain_read_cvtcolor_ms": round(med["plain"] * 1e3, 3),
            "pump_vs_plain": round(med["bus"] / med["plain"], 3),
            "pump_without_bus_put_vs_plain": round(med["nobus"] / med["plain"], 3)}


def run_conversion(rounds: int = 15, reps: int = 200) -> dict[str, float]:
    from hal.camera import from_bgr, to_bgr

    rng = np.random.default_rng(0)
    bgr = cv2.GaussianBlur(rng.integers(0, 256, (480, 640, 3), dtype=np.uint8), (7, 7), 0)
    yuyv = cv2.cvtColor(bgr, cv2.COLOR_BGR2YUV_YUYV)
    cases = {
        "to_bgr": (lambda: to_bgr(yuyv, "yuyv"), lambda: cv2.cvtColor(yuyv, cv2.COLOR_YUV2BGR_YUYV)),
        "from_bgr": (lambda: from_bgr(bgr, "yuyv"), lambda: cv2.cvtColor(bgr, cv2.COLOR_BGR2YUV_YUYV)),
    }
    out: dict[str, float] = {}
    for name, (ours, plain) in cases.items():
        ours_t, plain_t = [], []
        for _ in range(rounds):  # interleaved, so both see the same machine
            for fn, acc in ((ours, ours_t), (plain, plain_t)):
                t = time.perf_counter()
                for _ in range(reps):
                    fn()
                acc.append((time.perf_counter() - t) / reps)
        o, p = float(np.median(ours_t)), float(np.median(plain_t))
        out[f"{name}_ms"] = round(o * 1e3, 4)
        out[f"{name}_cvtcolor_ms"] = round(p * 1e3, 4)
        out[f"{name}_vs_cvtcolor"] = round(o / p, 3)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=8.0, help="measured window (default 8 s)")
    ap.add_argument("--warmup", type=float, default=3.0, help="start-up to leave out (default 3 s)")
    ap.add_argument("--cameras", type=int, default=5)
    ap.add_argument("--plain", metavar="VIDEO", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.plain:
        plain_loop(args.plain)
        return 0
    sys.path.insert(0, str(REPO))
    with tempfile.TemporaryDirectory(prefix="bench_camera_") as tmp:
        video = make_video(Path(tmp) / "cam640.avi")
        pub = run_publishers(video, args.cameras, args.seconds, args.warmup)
        inproc = run_inprocess(video)
    conv = run_conversion()
    goal = 1.3
    result = {
        "bench": "camera",
        "publish": pub,
        "per_frame_work": inproc,
        "conversion": conv,
        "goal_ratio": goal,
        "publish_meets_goal": pub["node_vs_plain"] <= goal,
        "publish_marginal_meets_goal": pub["node_marginal_vs_plain"] <= goal,
        "per_frame_work_meets_goal": inproc["pump_vs_plain"] <= goal,
        "camera_code_meets_goal": inproc["pump_without_bus_put_vs_plain"] <= goal,
        "conversion_meets_goal": max(conv["to_bgr_vs_cvtcolor"], conv["from_bgr_vs_cvtcolor"]) <= goal,
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
