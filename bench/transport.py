"""Bus transport benchmark (bus issue): one-way latency and throughput between processes.

Three transports in the same run, so the figures are ratios on the same noisy machine:
- `raw`: zenoh-python with bytes (callback subscribers), on the same session config (`Bus`) and
  publisher options (`topics.bus.publisher.zenoh_options()`) as the typed layer, so the
  typed/raw ratio measures only the layer's own work;
- `typed`: this layer (topics.bus: codec envelope, pydantic validation, SHM for frames);
- `zmq`: pyzmq PUB/SUB over tcp loopback.

Latency is measured ping-pong, as zenoh's own z_ping/z_pong do: one process sends, the other
answers each message with the same message, and one-way latency is half the round trip. Every
hop of `typed` decodes and validates the message and encodes it again; the pinger builds a new
message for every ping (for frames from a plain numpy array, so its pixels take the scratch copy
of topics/bus/wire.py; the ponger sends back the frame it received). (Sending at a fixed low
rate instead measures mostly how cold the CPU caches are between messages on a shared machine:
after a 5 ms idle gap the same Python decode costs 10x more.)

Throughput: 900 KB frames (640x480 BGR) to three subscriber processes, sent as fast as the
transport takes them; lost messages are counted. Payloads: ~1.2 KB (a LidarScan) and 900 KB
(a CameraFrame).

Prints one JSON object. `python bench/transport.py [--quick]`.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import socket
import struct
import threading
import time

import numpy as np

SMALL, BIG = "dex/lidar/bench/scan", "dex/camera/bench/frame"
PING, PONG = "/ping", "/pong"
STOP = 2**40  # sequence number that ends a ping-pong run


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def message(big: bool, seq: int):
    from topics.messages import CameraFrame, LidarScan

    if big:
        return CameraFrame(stamp=time.monotonic_ns(), camera_id="bench", encoding="bgr8",
                           width=640, height=480, sequence=seq, data=_FRAME)
    return LidarScan(stamp=time.monotonic_ns(), scan_index=seq, ranges=_RANGES, flags=_FLAGS,
                     reflectivity=_REFL)


_FRAME = np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8)
_RANGES = np.linspace(5, 20, 181, dtype=np.float32)
_FLAGS = np.zeros(181, np.uint16)
_REFL = np.full(181, 40, np.uint8)


def payload_size(big: bool) -> int:
    from topics import codec

    return len(codec.encode(message(big, 0)))


# ---- endpoints of one transport: put(seq) and on_message(callback(seq)) ---------------------
class Endpoint:
    """Send and receive sequence numbers over one transport, as `kind` would carry them."""

    def __init__(self, kind: str, big: bool, listen: str | None, connect: str | None) -> None:
        self.kind, self.big = kind, big
        self.blob = bytearray(payload_size(big))
        if kind == "zmq":
            import zmq

            self.ctx = zmq.Context()
            self.pub = self.ctx.socket(zmq.PUB)
            self.sub = self.ctx.socket(zmq.SUB)
            self.sub.setsockopt(zmq.SUBSCRIBE, b"")
            self.sub.RCVTIMEO = 200
            self._thread = None
        else:
            from topics.bus import Bus, BusConfig

            self.bus = Bus(BusConfig(listen=[listen] if listen else ["tcp/127.0.0.1:0"],
                                     connect=[connect] if connect else []))

    def open(self, out_key: str | None, in_key: str | None, on_seq, zmq_out: str = "",
             zmq_in: str = "") -> None:
        key = BIG if self.big else SMALL
        if self.kind == "zmq":
            if zmq_out:
                self.pub.bind(zmq_out)
            if zmq_in:
                self.sub.connect(zmq_in)
                import zmq

                def loop() -> None:
                    while not self._stop:
                        try:
                            m = self.sub.recv(copy=False)
                        except zmq.Again:
                            continue
                        except zmq.ZMQError:
                            return
                        on_seq(struct.unpack_from("<q", m.buffer)[0])

                self._stop = False
                self._thread = threading.Thread(target=loop, daemon=True)
                self._thread.start()
            return
        if self.kind == "raw":
            from topics.bus.publisher import zenoh_options

            if out_key:  # the same session config and publisher options as the typed layer
                self._zp = self.bus.session.declare_publisher(key + out_key, **zenoh_options())
            if in_key:
                self.bus.session.declare_subscriber(
                    key + in_key, lambda s: on_seq(struct.unpack_from("<q", s.payload.to_bytes())[0]))
            return
        from topics.bus.subscriber import declare_decoding
        from topics.messages import CameraFrame, LidarScan

        model = CameraFrame if self.big else LidarScan
        if out_key:
            self._tp = self.bus.publisher(key + out_key, model)
        if in_key:
            field = "sequence" if self.big else "scan_index"
            declare_decoding(self.bus.session, key + in_key, model,
                             lambda _k, m: on_seq(getattr(m, field), m))

    def put(self, seq: int, msg=None) -> None:
        if self.kind == "typed":
            self._tp.put(msg if msg is not None else message(self.big, seq))
            return
        struct.pack_into("<q", self.blob, 0, seq)
        if self.kind == "zmq":
            self.pub.send(self.blob, copy=False)
        else:
            self._zp.put(bytes(self.blob) if not self.big else self.blob)

    def close(self) -> None:
        if self.kind == "zmq":
            self._stop = True
            if getattr(self, "_thread", None) is not None:
                self._thread.join(timeout=2)  # a zmq socket must not close under its reader
            self.pub.close(0)
            self.sub.close(0)
            self.ctx.term()
        else:
            self.bus.close()


# ---- latency: ping-pong ------------------------------------------------------------------
def ponger(kind: str, big: bool, ep: str, zin: str, zout: str, ready) -> None:
    e = Endpoint(kind, big, None, ep)
    done = threading.Event()

    def echo(seq: int, msg=None) -> None:
        e.put(seq, msg)  # typed: the decoded message goes back, encoded again
        if seq == STOP:
            done.set()

    e.open(PONG, PING, echo, zmq_out=zout, zmq_in=zin)
    ready.set()
    done.wait(timeout=120)
    time.sleep(0.2)
    e.close()


def latency(kind: str, big: bool, n: int) -> dict:
    ctx = mp.get_context("spawn")
    ep = f"tcp/127.0.0.1:{free_port()}"
    zping, zpong = f"tcp://127.0.0.1:{free_port()}", f"tcp://127.0.0.1:{free_port()}"
    ready = ctx.Event()
    proc = ctx.Process(target=ponger, args=(kind, big, ep, zping, zpong, ready))
    e = Endpoint(kind, big, ep, None)
    got = threading.Event()
    last = [None]

    def on_pong(seq: int, _msg=None) -> None:
        last[0] = seq
        got.set()

    e.open(PING, PONG, on_pong, zmq_out=zping, zmq_in=zpong)
    proc.start()
    ready.wait(timeout=60)
    # Warm up until the route both ways is up (a ping may be lost before that).
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        got.clear()
        e.put(0)
        if got.wait(0.2):
            break
    rtts, lost = [], 0
    for i in range(1, n + 1):
        got.clear()
        t0 = time.perf_counter_ns()
        e.put(i)
        if not got.wait(2.0):
            lost += 1
            continue
        rtts.append(time.perf_counter_ns() - t0)
    e.put(STOP)
    proc.join(timeout=30)
    if proc.is_alive():
        proc.kill()
    e.close()
    one_way = np.asarray(rtts, dtype=np.float64) / 2e3
    return {"p50_us": round(float(np.percentile(one_way, 50)), 1),
            "p99_us": round(float(np.percentile(one_way, 99)), 1), "samples": len(rtts),
            "lost": lost}


# ---- throughput: one publisher, three subscribers ------------------------------------------
def counter(kind: str, ep: str, zin: str, n: int, ready, out) -> None:
    e = Endpoint(kind, True, None, ep)
    stats = {"count": 0, "first": 0, "last": 0}
    warm = threading.Event()

    def on_seq(seq: int, _msg=None) -> None:
        if seq == 0:
            warm.set()
            return
        now = time.monotonic_ns()
        if stats["count"] == 0:
            stats["first"] = now
        stats["count"] += 1
        stats["last"] = now

    e.open(None, PING, on_seq, zmq_in=zin)
    warm.wait(timeout=60)
    ready.set()
    deadline = time.monotonic() + 120
    while stats["count"] < n and time.monotonic() < deadline:
        time.sleep(0.02)
        if stats["count"] and time.monotonic_ns() - stats["last"] > 3e9:
            break
    out.put(stats)
    e.close()


def throughput(kind: str, seconds: float, subs: int = 3) -> dict:
    """Send frames as fast as the transport takes them for `seconds` (sustained, so a queue
    cannot hide what a transport drops), and count what each subscriber receives."""
    n = 10**9  # the counters stop when the frames stop
    ctx = mp.get_context("spawn")
    ep = f"tcp/127.0.0.1:{free_port()}"
    zout = f"tcp://127.0.0.1:{free_port()}"
    out = ctx.Queue()
    readies = [ctx.Event() for _ in range(subs)]
    e = Endpoint(kind, True, ep, None)
    e.open(PING, None, None, zmq_out=zout)
    procs = [ctx.Process(target=counter, args=(kind, ep, zout, n, r, out)) for r in readies]
    for p in procs:
        p.start()
    deadline = time.monotonic() + 60
    while not all(r.is_set() for r in readies) and time.monotonic() < deadline:
        e.put(0)  # warm-up frames until every subscriber has one
        time.sleep(0.05)
    time.sleep(0.2)
    t0 = time.monotonic_ns()
    end_at = time.monotonic() + seconds
    sent = 0
    while time.monotonic() < end_at:
        sent += 1
        e.put(sent)
    results = [out.get(timeout=180) for _ in procs]
    for p in procs:
        p.join(timeout=30)
        if p.is_alive():
            p.kill()
    e.close()
    total = sum(r["count"] for r in results)
    end = max(r["last"] for r in results)
    span = (end - t0) / 1e9
    return {"seconds": seconds, "sent": sent * subs, "received": total, "lost": sent * subs - total,
            "delivered_msgs_per_s": round(total / span, 1) if span > 0 else None,
            "delivered_MB_per_s": round(total * payload_size(True) / span / 1e6, 1) if span else None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer messages (a smoke run)")
    args = ap.parse_args()
    n_small, n_big, t_tp = (300, 100, 2.0) if args.quick else (2000, 500, 5.0)
    res: dict = {"method": "latency: ping-pong, one-way = RTT/2; throughput: 3 subscriber processes, "
                           "frames sent as fast as taken for a fixed time",
                 "payload_bytes": {"small": payload_size(False), "big": payload_size(True)}}
    lat = {}
    for kind in ("raw", "typed", "zmq"):
        lat[f"{kind}_1k"] = latency(kind, False, n_small)
        lat[f"{kind}_900k"] = latency(kind, True, n_big)
    res["latency"] = lat
    tp = {kind: throughput(kind, t_tp) for kind in ("typed", "zmq")}
    res["throughput_900k_3subs"] = tp

    def r(a, b):
        return round(a / b, 3) if a and b else None

    ratios = {
        "typed_vs_raw_p50_1k": r(lat["typed_1k"]["p50_us"], lat["raw_1k"]["p50_us"]),
        "typed_vs_zmq_p50_900k": r(lat["typed_900k"]["p50_us"], lat["zmq_900k"]["p50_us"]),
        "typed_vs_zmq_throughput_900k_3subs": r(tp["typed"]["delivered_msgs_per_s"],
                                                tp["zmq"]["delivered_msgs_per_s"]),
    }
    res["ratios"] = ratios
    res["goals_met"] = {
        "typed_p50_1k_at_most_1.25x_raw": (ratios["typed_vs_raw_p50_1k"] or 9) <= 1.25,
        "typed_p50_900k_at_most_1.0x_zmq": (ratios["typed_vs_zmq_p50_900k"] or 9) <= 1.0,
        "typed_throughput_at_least_2x_zmq_no_loss":
            (ratios["typed_vs_zmq_throughput_900k_3subs"] or 0) >= 2.0 and tp["typed"]["lost"] == 0,
    }
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
