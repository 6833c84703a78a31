"""Benchmark of the SICK LMS291-S14 path; prints one JSON object.

- parse: StreamParser + C4h decode of recorded-size scans fed in 64-byte reads, per scan, as a
  fraction of the device's 13.32 ms scan period (goal < 5 %), and against a plain os.read of
  the same bytes through a pseudo-terminal measured in the same run.
- latency: the emulator (its own process) notes when it writes each scan's last byte to the
  pty; the driver notes when it has the decoded scan. Baseline: a plain os.read loop on the same
  port and stream, same run. Goal: median driver latency < 2 ms. Then the same through the node
  to a message on the Zenoh bus.

    python bench/sick.py
"""

from __future__ import annotations

import bisect
import json
import multiprocessing as mp
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import tty
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hal.sick import replies as rep  # noqa: E402
from hal.sick.driver import DriverConfig, SickDriver  # noqa: E402
from hal.sick.emulator.scene import RoadScene  # noqa: E402
from hal.sick.parser import StreamParser  # noqa: E402
from hal.sick.ranges import RangeCoding  # noqa: E402
from hal.sick.telegram import Telegram, reply  # noqa: E402
from hal.sick.timing import SCAN_PERIOD_S  # noqa: E402

FRAME = 561  # C4h with real-time indices


def _frames(n: int) -> bytes:
    scene, coding = RoadScene(), RangeCoding()
    out = bytearray()
    for i in range(n):
        r, f = scene(i)
        out += reply(0xC4, rep.encode_range_reflectivity(r, f, coding, indices=(i & 0xFF, i)))
    return bytes(out)


def bench_parse(n: int = 400, chunk: int = 64) -> dict[str, float]:
    stream = _frames(n)
    coding = RangeCoding()
    best = float("inf")
    for _ in range(5):
        p = StreamParser()
        t0 = time.perf_counter()
        for i in range(0, len(stream), chunk):
            for ev in p.feed(stream[i:i + chunk]):
                if isinstance(ev, Telegram):
                    rep.range_reflectivity(ev, coding)
        best = min(best, time.perf_counter() - t0)
        assert p.stats.telegrams == n
    # baseline: the same bytes through a pty with plain os.read, same chunking
    m, s = os.openpty()
    tty.setraw(s)
    base = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for i in range(0, len(stream), chunk):
            os.write(m, stream[i:i + chunk])
            os.read(s, chunk)
        base = min(base, time.perf_counter() - t0)
    os.close(m)
    os.close(s)
    per = best / n
    return {"parse_us_per_scan": round(per * 1e6, 1),
            "parse_fraction_of_scan_period": round(per / SCAN_PERIOD_S, 5),
            "baseline_pty_read_us_per_scan": round(base / n * 1e6, 1),
            "parse_vs_pty_read_ratio": round(best / base, 3)}


def _emulator_proc(link: str, stop: mp.Event, out: mp.Queue) -> None:
    from hal.sick.emulator.runner import Emulator

    emu = Emulator(link, record_last_bytes=True)
    t = threading.Thread(target=emu.run, args=(stop,))
    t.start()
    stop.wait()
    t.join()
    out.put(emu.stats.last_bytes)


def _latencies(arrivals: list[tuple[int, int]], sent: list[tuple[int, int]]) -> list[float]:
    """Match each arrival (index, t) to the latest write of that index before t; ms."""
    by_index: dict[int, list[int]] = {}
    for idx, t in sent:
        by_index.setdefault(idx, []).append(t)
    out = []
    for idx, t in arrivals:
        ts = by_index.get(idx, [])
        k = bisect.bisect_right(ts, t) - 1
        if k >= 0 and t - ts[k] < 1e9:
            out.append((t - ts[k]) / 1e6)
    return out


def _stats(ms: list[float]) -> dict[str, float]:
    if not ms:
        return {"n": 0}
    a = np.array(ms)
    return {"n": len(ms), "median_ms": round(float(np.median(a)), 3),
            "p95_ms": round(float(np.percentile(a, 95)), 3)}


def _raw_read(fd: int, seconds: float) -> list[tuple[int, int]]:
    """Baseline: plain os.read; a frame is complete when its 561st byte has arrived."""
    buf = bytearray()
    got: list[tuple[int, int]] = []
    end = time.monotonic() + seconds
    os.set_blocking(fd, True)
    while time.monotonic() < end:
        buf += os.read(fd, 4096)
        now = time.monotonic_ns()
        while True:
            start = buf.find(b"\x02\x80\x2b\x02\xc4")
            if start < 0 or len(buf) - start < FRAME:
                break
            got.append((buf[start + FRAME - 5], now))  # scan index sits before tel. index
            del buf[:start + FRAME]
    return got


def _node_arrivals(link: str, seconds: float) -> list[tuple[int, int]]:
    from tests.conftest import free_port
    from topics.bus import ENV_BUS, Bus, BusConfig
    from topics.bus.subscriber import declare_decoding
    from topics.messages import LidarScan

    ep = f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(listen=[ep]))
    got: list[tuple[int, int]] = []
    sub = declare_decoding(bus.session, "dex/lidar/road/scan", LidarScan,
                           lambda _k, m: got.append((m.scan_index, time.monotonic_ns())))
    env = dict(os.environ, **{ENV_BUS: BusConfig(connect=[ep]).to_json()})
    proc = subprocess.Popen([sys.executable, "-m", "topics.runtime", "hal.sick.node:SickNode",
                             "--name", "bench_lidar", "--params",
                             json.dumps({"port": link, "baud": 500000})],
                            cwd=REPO, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 20
        while not got and time.monotonic() < deadline:
            time.sleep(0.05)
        got.clear()
        time.sleep(seconds)
        result = list(got)
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        sub.undeclare()
        bus.close()
    return result


def bench_latency(seconds: float = 3.0) -> dict[str, object]:
    tmp = tempfile.mkdtemp(prefix="sick-bench-")
    link = os.path.join(tmp, "lms")
    ctx = mp.get_context("spawn")
    stop, out = ctx.Event(), ctx.Queue()
    proc = ctx.Process(target=_emulator_proc, args=(link, stop, out))
    proc.start()
    try:
        deadline = time.monotonic() + 15
        while not os.path.exists(link) and time.monotonic() < deadline:
            time.sleep(0.02)
        drv = SickDriver(DriverConfig(port=link, baud=500000), clock_ns=time.monotonic_ns)
        drv.connect()
        arrivals: list[tuple[int, int]] = []
        baseline: list[tuple[int, int]] = []
        assert drv.link is not None
        # alternate windows, so machine noise hits driver and baseline alike
        for _ in range(6):
            drv.parser.clear()
            end = time.monotonic() + seconds / 6
            while time.monotonic() < end:
                arrivals += [(ev.scan.scan_index or 0, ev.received_ns) for ev in drv.read(0.05)]
            baseline += _raw_read(drv.link.port.fileno(), seconds / 6)  # same port and stream
        drv.close()
        node = _node_arrivals(link, seconds)
    finally:
        stop.set()
        sent = out.get(timeout=20)
        proc.join(10)
    return {"driver": _stats(_latencies(arrivals, sent)),
            "baseline_os_read": _stats(_latencies(baseline, sent)),
            "node_to_bus": _stats(_latencies(node, sent))}


def main() -> None:
    parse = bench_parse()
    lat = bench_latency()
    d, b, n = lat["driver"], lat["baseline_os_read"], lat["node_to_bus"]
    result = {
        "bench": "sick",
        **parse,
        "parse_goal_fraction": 0.05,
        "latency_driver": d,
        "latency_baseline_os_read": b,
        "latency_node_to_bus": n,
        "driver_vs_baseline_median_ratio": (round(d["median_ms"] / b["median_ms"], 2)
                                            if d.get("n") and b.get("n") else None),
        "node_vs_baseline_median_ratio": (round(n["median_ms"] / b["median_ms"], 2)
                                          if n.get("n") and b.get("n") else None),
        "latency_goal_median_ms": 2.0,
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
