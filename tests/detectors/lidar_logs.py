"""MCAP logs of a drive past curbs for the lidar_road tests: a scan and a vehicle state (8 m/s,
straight) at each stamp, as the LMS291 and the vehicle link record them."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from logs.mcapfile import McapLogWriter
from modules.detect_common.drive import scene_lidar
from modules.detect_common.synthetic import lidar_scan, road_lidar
from topics.codec import encode
from topics.messages import PhysicalState

SCAN_PERIOD_NS = 13_333_333  # 75 Hz
T0 = 1_000_000_000


def scan_stamps(n: int) -> list[int]:
    return [T0 + (k + 1) * SCAN_PERIOD_NS for k in range(n)]


def write_lidar_log(path: Path, stamps: list[int], *,
                    state_bytes: Callable[[int, bytes], bytes] | None = None,
                    scan_bytes: Callable[[int, bytes], bytes] | None = None,
                    extra: Callable[[McapLogWriter, int, int], None] | None = None) -> Path:
    """Scan k (scan_index k) and its state at `stamps[k]`. `state_bytes` / `scan_bytes` may
    replace record k's payload (a damaged record); `extra(writer, k, stamp)` writes more."""
    lid = road_lidar()
    rng = np.random.default_rng(0)
    w = McapLogWriter(str(path), chunk_bytes=16 * 1024)
    ch_s = w.channel("dex/lidar/road/scan", "dex.LidarScan")
    ch_v = w.channel("dex/vehicle/state", PhysicalState.SCHEMA)
    for k, t in enumerate(stamps):
        state = encode(PhysicalState(stamp=t, latitude=41.5, longitude=-81.6, heading=0, speed=8.0))
        w.write(ch_v, t, t, state if state_bytes is None else state_bytes(k, state))
        scan = lidar_scan(scene_lidar("nqe_curbs"), lid, rng, stamp=t)
        scan.scan_index = k
        w.write(ch_s, t, t, encode(scan) if scan_bytes is None else scan_bytes(k, encode(scan)))
        if extra is not None:
            extra(w, k, t)
    w.close()
    return path
