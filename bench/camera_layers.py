"""Where a camera node's paced CPU goes, layer by layer (cameras issue): prints one JSON object.

Four processes play the same 640x480 MJPG file at 15 Hz side by side for the same window:
- `plain`: `VideoCapture.read` + `cvtColor(BGR->YUYV)` (bench/camera.py's baseline);
- `pump`: `hal.camera.pump.CameraPump` with no publisher (the camera code, paced);
- `pump_bus`: the same pump with a bare `topics.bus` Publisher to a subscriber in this process
  (the bus without the module runtime);
- `node`: the full `hal.camera.node:CameraNode` module.
For each: CPU ms and wake-ups a frame by thread group (python, zenoh, shm_watchdog) from
`/proc/PID/task/*/schedstat`, and the total against `plain`. bench/camera.py measures the goal
(five nodes against five plain processes); this one says which layer the difference is in.

    python bench/camera_layers.py [--seconds 12]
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

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from camera import FPS, make_video, split_per_frame, stop_all, thread_times  # noqa: E402


def pump_process(video: str, with_bus: bool) -> None:
    """Body of the `pump` and `pump_bus` processes: run the pump until killed."""
    import cv2

    from hal.camera.pump import CameraPump

    cv2.setNumThreads(1)  # as the camera node does
    publish = lambda _msg: None  # noqa: E731
    bus = None
    if with_bus:
        from topics.bus import Bus, BusConfig

        bus = Bus(BusConfig.from_env())  # held for the process's life: its session closes with it
        publish = bus.publisher("dex/camera/pump_bus/frame").put
    CameraPump(f"file:{video}?fps={FPS:g}&loop=1", "pump_bus" if with_bus else "pump", publish,
               reuse_buffer=True).run(threading.Event())
    del bus


def measure(video: Path, seconds: float, warmup: float) -> dict:
    from tests.conftest import free_port
    from topics.bus import ENV_BUS, Bus, BusConfig
    from topics.bus.subscriber import declare_decoding
    from topics.messages import CameraFrame

    ep = f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(listen=[ep]))
    got: dict[str, int] = {}
    sub = declare_decoding(bus.session, "dex/camera/*/frame", CameraFrame,
                           lambda key, _m: got.__setitem__(key, got.get(key, 0) + 1))
    env = dict(os.environ, **{ENV_BUS: BusConfig(connect=[ep]).to_json()})
    me = [sys.executable, __file__]
    cmds = {
        "plain": [sys.executable, str(REPO / "bench" / "camera.py"), "--plain", str(video)],
        "pump": [*me, "--pump", str(video)],
        "pump_bus": [*me, "--pump-bus", str(video)],
        "node": [sys.executable, "-m", "topics.runtime", "hal.camera.node:CameraNode", "--name", "node",
                 "--log-level", "WARNING", "--params",
                 json.dumps({"spec": f"file:{video}?fps={FPS:g}&loop=1", "camera_id": "node"})],
    }
    procs = {k: subprocess.Popen(c, cwd=REPO, env=env, stdout=subprocess.DEVNULL) for k, c in cmds.items()}
    try:
        time.sleep(warmup)
        before = {k: thread_times(p.pid) for k, p in procs.items()}
        t0 = time.monotonic()
        time.sleep(seconds)
        after = {k: thread_times(p.pid) for k, p in procs.items()}
        window = time.monotonic() - t0
    finally:
        stop_all(list(procs.values()))
        sub.undeclare()
        bus.close()
    frames = int(window * FPS)  # all four run on the same absolute 15 Hz schedule
    layers = {k: split_per_frame([before[k]], [after[k]], frames) for k in procs}
    total = {k: round(sum(v["cpu_ms"].values()), 3) for k, v in layers.items()}
    return {"window_s": round(window, 2), "frames_each": frames,
            "frames_received": {k.split("/")[2]: n for k, n in got.items()},
            "layers_per_frame": layers, "total_ms_per_frame": total,
            "vs_plain": {k: round(v / total["plain"], 3) for k, v in total.items() if k != "plain"}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=12.0, help="measured window (default 12 s)")
    ap.add_argument("--warmup", type=float, default=4.0, help="start-up to leave out (default 4 s)")
    ap.add_argument("--pump", metavar="VIDEO", help=argparse.SUPPRESS)
    ap.add_argument("--pump-bus", metavar="VIDEO", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.pump or args.pump_bus:
        pump_process(args.pump or args.pump_bus, with_bus=bool(args.pump_bus))
        return 0
    with tempfile.TemporaryDirectory(prefix="bench_camera_layers_") as tmp:
        result = measure(make_video(Path(tmp) / "cam640.avi"), args.seconds, args.warmup)
    print(json.dumps({"bench": "camera_layers", **result}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
