"""Benchmark of the vehicle link and the road network: prints one JSON object.

Every figure is a ratio to a baseline measured in the same run (the machine is noisy):
- wire decode of a 200-point trail (validated) / plain msgpack.unpackb of the same bytes;
- wire encode / the bus codec's encode of the same Breadcrumbs message;
- UDP round trip through two Links (decode + peer checks) / the same ping-pong on bare asyncio
  datagram endpoints, and / blocking sockets;
- controller core: simulated seconds per wall second (real-time factor), and one pursuit
  step / one bare bicycle step;
- RNDF parse + check of the DARPA sample / splitting the same file into tokens.
"""

from __future__ import annotations

import asyncio
import json
import math
import socket
import sys
import time
from collections.abc import Callable
from pathlib import Path

import msgpack
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hal.sim.bicycle import BicycleState, VehicleParams, step  # noqa: E402
from hal.sim.vehicle_controller import ControllerCore, GpsErrorModel, GpsErrorParams  # noqa: E402
from hal.vehicle import protocol as p  # noqa: E402
from hal.vehicle.convert import breadcrumbs_from_wire  # noqa: E402
from hal.vehicle.link import Link  # noqa: E402
from modules.roadnet import LocalTangentPlane, parse_rndf  # noqa: E402
from topics import codec  # noqa: E402

SAMPLE = ROOT.parent / "shared" / "data" / "rndf" / "darpa_sample_rndf_rev1.5.rndf"
FRAME = LocalTangentPlane(29.446, -98.607)


def best_us(fn: Callable[[], object], n: int, repeat: int = 5) -> float:
    """Best of `repeat` runs of `n` calls, microseconds per call."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


def trail(n: int = 200) -> p.WireBreadcrumbs:
    th = np.arange(n) / 30.0
    lat, lon = FRAME.to_latlon(30 - 30 * np.cos(th), 30 * np.sin(th))
    return p.WireBreadcrumbs(stamp=1, latitude=lat, longitude=lon, speed_limit=np.full(n, 5.0))


def bench_codec() -> dict[str, float]:
    t = trail()
    data = p.encode_breadcrumbs(t, 1)
    dec = best_us(lambda: p.decode(data), 2000)
    raw = best_us(lambda: msgpack.unpackb(data[p.HEADER.size:]), 2000)
    msg = breadcrumbs_from_wire(t)
    enc = best_us(lambda: p.encode_breadcrumbs(t, 1), 2000)
    bus = best_us(lambda: codec.encode(msg), 2000)
    return {"decode_us": round(dec, 2), "decode_vs_unpackb": round(dec / raw, 2),
            "encode_us": round(enc, 2), "encode_vs_bus_codec": round(enc / bus, 2),
            "datagram_bytes": len(data)}


async def _link_rtt(data: bytes, n: int) -> float:
    a = Link(("127.0.0.1", 0), None, [("127.0.0.1", 0)], [p.MsgType.BREADCRUMBS])
    b = Link(("127.0.0.1", 0), None, [("127.0.0.1", 0)], [p.MsgType.BREADCRUMBS])
    a.remote, b.remote = await b.open(), await a.open()
    t0 = time.perf_counter()
    for i in range(n):  # ping-pong: a -> b -> a
        a.send_bytes(data[:8] + (2 * i + 1).to_bytes(4, "big") + data[12:])
        assert await b.recv(2.0) is not None
        b.send_bytes(data[:8] + (2 * i + 2).to_bytes(4, "big") + data[12:])
        assert await a.recv(2.0) is not None
    dt = (time.perf_counter() - t0) / n
    a.close()
    b.close()
    return dt * 1e6


def _raw_rtt(data: bytes, n: int) -> float:
    a, b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM), socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    a.bind(("127.0.0.1", 0))
    b.bind(("127.0.0.1", 0))
    a.settimeout(2.0)
    b.settimeout(2.0)
    t0 = time.perf_counter()
    for _ in range(n):
        a.sendto(data, b.getsockname())
        b.recvfrom(65536)
        b.sendto(data, a.getsockname())
        a.recvfrom(65536)
    dt = (time.perf_counter() - t0) / n
    a.close()
    b.close()
    return dt * 1e6


class _Echo(asyncio.DatagramProtocol):
    """A bare asyncio endpoint: the event-loop part of the Link, without decode or checks."""

    def __init__(self) -> None:
        self.queue: asyncio.Queue[bytes] = asyncio.Queue()

    def datagram_received(self, data: bytes, addr: object) -> None:
        self.queue.put_nowait(data)


async def _asyncio_rtt(data: bytes, n: int) -> float:
    loop = asyncio.get_running_loop()
    ta, pa = await loop.create_datagram_endpoint(_Echo, local_addr=("127.0.0.1", 0))
    tb, pb = await loop.create_datagram_endpoint(_Echo, local_addr=("127.0.0.1", 0))
    a_addr, b_addr = ta.get_extra_info("sockname"), tb.get_extra_info("sockname")
    t0 = time.perf_counter()
    for _ in range(n):
        ta.sendto(data, b_addr)
        await asyncio.wait_for(pb.queue.get(), 2.0)
        tb.sendto(data, a_addr)
        await asyncio.wait_for(pa.queue.get(), 2.0)
    dt = (time.perf_counter() - t0) / n
    ta.close()
    tb.close()
    return dt * 1e6


def bench_udp() -> dict[str, float]:
    data = p.encode_breadcrumbs(trail(), 1)
    link = min(asyncio.run(_link_rtt(data, 500)) for _ in range(3))
    bare = min(asyncio.run(_asyncio_rtt(data, 500)) for _ in range(3))
    raw = min(_raw_rtt(data, 500) for _ in range(3))
    return {"link_rtt_us": round(link, 1), "link_rtt_vs_bare_asyncio": round(link / bare, 2),
            "link_rtt_vs_blocking_socket": round(link / raw, 2)}


def bench_controller() -> dict[str, float]:
    t = trail()
    core = ControllerCore(FRAME, BicycleState(0.0, 0.0, 0.0, 5.0), GpsErrorModel(GpsErrorParams(), np.random.default_rng(0)))
    core.on_breadcrumbs(t, 0.0)
    t0 = time.perf_counter()
    sim = 0.0
    while sim < 20.0:  # 2000 pursuit steps of 10 ms
        sim += 0.1
        core.on_breadcrumbs(t, sim)  # resent at 10 Hz, as the VBIL does
        core.advance(sim)
    wall = time.perf_counter() - t0
    vp = VehicleParams()
    s = BicycleState(speed=5.0)
    bare = best_us(lambda: step(s, vp, 0.01, 0.05, 0.0), 5000)
    return {"realtime_factor": round(sim / wall, 1), "pursuit_step_us": round(wall / 2000 * 1e6, 1),
            "pursuit_step_vs_bicycle_step": round(wall / 2000 * 1e6 / bare, 1)}


def bench_rndf() -> dict[str, float]:
    text = SAMPLE.read_text()
    parse = best_us(lambda: parse_rndf(text, SAMPLE), 20)
    split = best_us(lambda: [ln.split() for ln in text.splitlines()], 20)
    return {"rndf_parse_ms": round(parse / 1000, 2), "rndf_parse_vs_split": round(parse / split, 1)}


def main() -> None:
    out: dict[str, float] = {}
    for part in (bench_codec, bench_udp, bench_controller, bench_rndf):
        out.update(part())
    print(json.dumps(out))


if __name__ == "__main__":
    main()
