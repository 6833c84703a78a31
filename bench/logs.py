"""Log benchmark (logs issue, thesis 5.1): sustained recording of DEXTER's sensor load, and
seeking against reading the whole file, each as a ratio against a baseline of the same run.

Recording: another process publishes the full sensor load of DEXTER (five 640x480 YUV422
cameras at 15 Hz = 46 MB/s, the LIDAR at 75 Hz, six detectors' line reports at 10 Hz) for
`--seconds`; `dexlaunch record` records it once per compression. Reported: drops (the
recorder's queue) and lost messages (published but not in the file), the recorder's CPU in % of
one core, and the same CPU as a ratio to a baseline process that only receives the samples
(`declare_subscriber("dex/**")` and `to_bytes()`, the least any Python recorder must do).
The frames are a real road image (Udacity) converted to YUYV, shifted and with sensor noise.

Seek: a ~1 GB log is written in a temp dir (deleted after). Time to the first message at
random offsets (open the file + index seek, what `dexlaunch play --start` does) against the
time to read every message sequentially, in the same run.

Prints one JSON object. `python bench/logs.py [--quick]`.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

CAMERAS = ["front_center", "front_left", "front_right", "side_left", "side_right"]
DETECTORS = ["edge_crawler", "rake_edge", "color_roadbed", "texture", "side_camera", "lidar_road"]
IMAGE = REPO.parent / "shared" / "data" / "udacity-lanelines" / "test_images" / "solidWhiteRight.jpg"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def yuyv_frames(n: int) -> list[np.ndarray]:
    """`n` different 640x480 YUYV frames of a real road image, shifted, with sensor noise."""
    import cv2

    bgr = cv2.resize(cv2.imread(str(IMAGE)), (640, 480)) if IMAGE.exists() else (
        np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8))
    rng = np.random.default_rng(1)
    out = []
    for i in range(n):
        img = np.roll(bgr, 3 * i, axis=1).astype(np.int16)
        img += rng.normal(0, 2.0, img.shape).astype(np.int16)  # sensor noise: it limits compression
        yuv = cv2.cvtColor(np.clip(img, 0, 255).astype(np.uint8), cv2.COLOR_BGR2YUV)
        f = np.empty((480, 640, 2), np.uint8)
        f[:, :, 0] = yuv[:, :, 0]
        f[:, 0::2, 1] = yuv[:, 0::2, 1]
        f[:, 1::2, 1] = yuv[:, 1::2, 2]
        out.append(f)
    return out


def sensor_messages(frames: list[np.ndarray]):
    """(period_s, key, make(i, stamp) -> message) of every stream of the load."""
    from topics.messages import CameraFrame, LidarScan, LineFit, LineReport

    def cam(name: str):
        return lambda i, t: CameraFrame(stamp=t, source=name, camera_id=name, encoding="yuyv",
                                        width=640, height=480, sequence=i,
                                        data=frames[(i + hash(name)) % len(frames)])

    ranges = np.linspace(2, 60, 181, dtype=np.float32)

    def lidar(i: int, t: int) -> LidarScan:
        return LidarScan(stamp=t, source="sick", scan_index=i, ranges=ranges,
                         flags=np.zeros(181, np.uint16), reflectivity=np.full(181, 9, np.uint8))

    def lines(name: str):
        return lambda i, t: LineReport(stamp=t, source=name, fits=[
            LineFit(a=1e-4, b=0.01, c=c + 1e-3 * i, confidence=0.7, valid_length=30.0)
            for c in (-5.4, -1.8, 1.8)])

    streams = [(1 / 15, f"dex/camera/{c}/frame", cam(c)) for c in CAMERAS]
    streams.append((1 / 75, "dex/lidar/road/scan", lidar))
    streams += [(1 / 10, f"dex/detect/{d}/lines", lines(d)) for d in DETECTORS]
    return streams


def publish(ep: str, seconds: float) -> None:
    """Child process: publish the load for `seconds`, print the count per topic as JSON."""
    from topics.bus import Bus, BusConfig

    bus = Bus(BusConfig(connect=[ep]))
    streams = sensor_messages(yuyv_frames(16))
    pubs = [bus.publisher(key) for _, key, _ in streams]
    time.sleep(1.0)  # let the recorder's subscription reach us
    t0 = time.monotonic()
    nxt = [t0] * len(streams)
    count = [0] * len(streams)
    while True:
        now = time.monotonic()
        if now - t0 >= seconds:
            break
        k = min(range(len(streams)), key=nxt.__getitem__)
        if nxt[k] > now:
            time.sleep(nxt[k] - now)
        pubs[k].put(streams[k][2](count[k], time.time_ns()))
        count[k] += 1
        nxt[k] += streams[k][0]
    print(json.dumps({streams[k][1]: count[k] for k in range(len(streams))}), flush=True)
    time.sleep(0.5)
    bus.close()
    os._exit(0)


def sink(ep: str) -> None:
    """Child process: the baseline recorder that receives every sample and does nothing."""
    from topics.bus import Bus, BusConfig

    bus = Bus(BusConfig(connect=[ep]))
    n = [0]

    def on(sample) -> None:
        sample.payload.to_bytes()
        if sample.attachment is not None:
            sample.attachment.to_bytes()
        n[0] += 1

    bus.session.declare_subscriber("dex/**", on)
    print("ready", flush=True)
    signal.sigwait({signal.SIGINT, signal.SIGTERM})
    print(json.dumps({"received": n[0]}), flush=True)
    os._exit(0)


def cpu_of(proc, window: tuple[float, float]) -> float:
    """% of one core `proc` used between two moments (psutil), sampled over the window."""
    import psutil

    p = psutil.Process(proc.pid)
    time.sleep(window[0])
    c0, w0 = sum(p.cpu_times()[:2]), time.monotonic()
    time.sleep(window[1])
    return 100 * (sum(p.cpu_times()[:2]) - c0) / (time.monotonic() - w0)


def record_run(ep: str, seconds: float, out_dir: Path, compression: str | None) -> dict:
    """One run: a recorder (or the baseline sink) and the publisher; figures of the recorder."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    if compression is None:
        rec = subprocess.Popen([sys.executable, __file__, "--sink", ep], cwd=REPO, env=env,
                               stdout=subprocess.PIPE, text=True)
        assert rec.stdout is not None and rec.stdout.readline().strip() == "ready"
        path = None
    else:
        path = out_dir / f"bench-{compression}.mcap"
        rec = subprocess.Popen([sys.executable, "-m", "dexlaunch", "record", "-o", str(path),
                                "--connect", ep, "--compression", compression,
                                "--exclude", "dex/status/**"], cwd=REPO, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(1.5)  # imports and session
    pub = subprocess.Popen([sys.executable, __file__, "--publish", ep, "--seconds", str(seconds)],
                           cwd=REPO, env=env, stdout=subprocess.PIPE, text=True)
    cpu = cpu_of(rec, (1.0 + 1.0, seconds - 2.0))  # steady state, after the publisher's start
    published = json.loads(pub.communicate(timeout=seconds + 60)[0].strip().splitlines()[-1])
    time.sleep(1.0)
    rec.send_signal(signal.SIGINT)
    out, _err = rec.communicate(timeout=60)
    res: dict = {"cpu_percent": round(cpu, 1), "published": sum(published.values())}
    if path is None:
        res["received"] = json.loads(out.strip().splitlines()[-1])["received"]
        return res
    from logs.reader import LogReader

    with LogReader(str(path)) as r:
        counts = {r.contents.channels[c].topic: n for c, n in (r.contents.counts or {}).items()}
    last = [ln for ln in out.splitlines() if ln.startswith("recorded ")]
    dropped = int(last[-1].split("; ")[1].split()[0]) if last else -1
    res.update(recorded=sum(counts.get(k, 0) for k in published),
               lost=sum(max(0, n - counts.get(k, 0)) for k, n in published.items()),
               dropped=dropped, file_mb=round(path.stat().st_size / 1e6, 1),
               raw_mb_per_s=round(_raw_rate(published, seconds), 1))
    path.unlink()
    return res


def _raw_rate(published: dict, seconds: float) -> float:
    frames = sum(n for k, n in published.items() if k.startswith("dex/camera/"))
    return frames * 640 * 480 * 2 / seconds / 1e6


def write_big_log(path: Path, target_bytes: int) -> tuple[int, float]:
    """A log of the sensor mix on synthetic log time, until it is `target_bytes` big."""
    from logs.mcapfile import McapLogWriter
    from logs.meta import schema_json
    from topics import codec

    streams = sensor_messages(yuyv_frames(16))
    w = McapLogWriter(str(path), compression="zstd")
    t0 = 1_700_000_000 * 10**9
    nxt = [0.0] * len(streams)
    count = [0] * len(streams)
    chans = [w.channel(key, mk(0, 0).SCHEMA, schema_data=schema_json(mk(0, 0).SCHEMA))
             for _, key, mk in streams]
    n = 0
    while w.bytes_written < target_bytes:
        k = min(range(len(streams)), key=nxt.__getitem__)
        t = t0 + int(nxt[k] * 1e9)
        w.write(chans[k], t, t, codec.encode(streams[k][2](count[k], t)))
        count[k] += 1
        nxt[k] += streams[k][0]
        n += 1
    w.close()
    return n, max(nxt)


def seek_bench(tmp: Path, target_bytes: int, trials: int) -> dict:
    from logs.reader import LogReader

    path = tmp / "big.mcap"
    t = time.perf_counter()
    n, duration = write_big_log(path, target_bytes)
    gen_s = time.perf_counter() - t
    size = path.stat().st_size
    t = time.perf_counter()
    with LogReader(str(path)) as r:
        seq_n = sum(1 for _ in r.messages())
    seq_s = time.perf_counter() - t
    rng = random.Random(42)
    seeks = []
    for _ in range(trials):
        off = rng.uniform(0, duration * 0.95)
        t = time.perf_counter()
        with LogReader(str(path)) as r:
            first = next(r.messages(start=r.start_time + int(off * 1e9)))
        seeks.append(time.perf_counter() - t)
        assert first.log_time >= r.start_time + int(off * 1e9)
    path.unlink()
    med = float(np.median(seeks))
    return {"file_mb": round(size / 1e6), "messages": n, "log_seconds": round(duration, 1),
            "generate_s": round(gen_s, 1), "sequential_read_s": round(seq_s, 3),
            "sequential_messages": seq_n, "seek_to_first_message_ms_median": round(med * 1e3, 2),
            "seek_ms_max": round(max(seeks) * 1e3, 2), "seek_speedup_x": round(seq_s / med, 1),
            "goal_speedup_x": 50, "goal_met": seq_s / med >= 50}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="shorter runs, a 200 MB log")
    ap.add_argument("--seconds", type=float, default=None)
    ap.add_argument("--publish", metavar="EP")
    ap.add_argument("--sink", metavar="EP")
    args = ap.parse_args()
    if args.publish:
        publish(args.publish, args.seconds or 10.0)
        return
    if args.sink:
        sink(args.sink)
        return
    from topics.bus import Bus, BusConfig

    seconds = args.seconds or (6.0 if args.quick else 12.0)
    ep = f"tcp/127.0.0.1:{free_port()}"
    hub = Bus(BusConfig(listen=[ep]))
    result: dict = {"bench": "logs", "cores": os.cpu_count(), "record_seconds": seconds}
    with tempfile.TemporaryDirectory(prefix="dexlogs-") as tmp:
        base = record_run(ep, seconds, Path(tmp), None)
        result["baseline_receive_only"] = base
        runs = {}
        for comp in ("zstd", "lz4", "none"):
            r = record_run(ep, seconds, Path(tmp), comp)
            r["cpu_vs_receive_only_x"] = round(r["cpu_percent"] / max(base["cpu_percent"], 0.1), 2)
            r["goal_met"] = r["dropped"] == 0 and r["lost"] == 0 and r["cpu_percent"] < 50
            runs[comp] = r
        result["record"] = runs
        hub.close()
        result["seek"] = seek_bench(Path(tmp), (200 if args.quick else 1000) * 10**6,
                                    5 if args.quick else 9)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
