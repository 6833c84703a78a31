"""The simulated vehicle controller as a real process, driven over loopback UDP."""

from __future__ import annotations

import asyncio
import json
import socket
import sys

import numpy as np

from hal.vehicle import protocol as p
from hal.vehicle.link import Link
from tests.vehicle.paths import FRAME, ORIGIN, crumbs, curve_xy, distance_to_curve

LEAD = 10.0


async def _line(proc: asyncio.subprocess.Process, timeout: float) -> dict:
    assert proc.stdout is not None
    raw = await asyncio.wait_for(proc.stdout.readline(), timeout)
    assert raw, "controller exited without output"
    return json.loads(raw)


async def _drive() -> None:
    bridge = Link(("127.0.0.1", 0), None, [("127.0.0.1", 0)], [p.MsgType.STATE])
    host, port = await bridge.open()
    lat0, lon0 = FRAME.to_latlon(0.0, -LEAD)
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "hal.sim.vehicle_controller", "--listen", "127.0.0.1:0",
        "--send-to", f"{host}:{port}", "--origin", f"{ORIGIN[0]},{ORIGIN[1]}",
        "--start", f"{float(lat0)!r},{float(lon0)!r},0", "--start-speed", "5",
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
    stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stranger.bind(("127.0.0.1", 0))
    try:
        ready = await _line(proc, 20.0)
        bridge.remote = (ready["listening"][0], ready["listening"][1])
        trail = crumbs(curve_xy(lead=LEAD), 5.0)
        loop = asyncio.get_running_loop()

        # 4.5 s of driving: trails at 10 Hz, states collected as they come (50 Hz).
        states: list[p.WireState] = []
        end = loop.time() + 4.5
        next_send = loop.time()
        while loop.time() < end:
            if loop.time() >= next_send:
                bridge.send_bytes(p.encode_breadcrumbs(trail, bridge.next_sequence()))
                next_send += 0.1
            got = await bridge.recv(0.02)
            if got is not None:
                states.append(got.message)
        assert len(states) > 120  # 50 Hz for 4.5 s, with room for a slow start or a busy machine
        en = FRAME.to_en([s.latitude for s in states], [s.longitude for s in states])
        on_curve = en[:, 1] > 0.0
        assert on_curve.sum() > 25  # it reached the 30 m radius curve and drove on it
        err = [distance_to_curve(x, y, lead=LEAD) for x, y in en]
        assert max(err) < 0.10
        assert np.mean([s.speed for s in states[-25:]]) > 4.5

        # Breadcrumbs stop: it brakes to a stop and stays there.
        stopped_at = None
        end = loop.time() + 4.0
        while loop.time() < end:
            got = await bridge.recv(0.1)
            if got is not None and got.message.speed == 0.0:
                stopped_at = FRAME.to_en(got.message.latitude, got.message.longitude)
                break
        assert stopped_at is not None, "the controller did not stop after the breadcrumbs stopped"
        later: list[p.WireState] = []
        end = loop.time() + 0.3
        while loop.time() < end:
            if (got := await bridge.recv(0.05)) is not None:
                later.append(got.message)
        assert later, "the controller stopped sending its state"
        last = later[-1]
        assert all(s.speed == 0.0 for s in later)
        assert np.linalg.norm(FRAME.to_en(last.latitude, last.longitude) - stopped_at) < 1e-6

        # Bad datagrams at the controller: each is dropped and counted.
        good = p.encode_breadcrumbs(trail, bridge.next_sequence())
        bridge.send_bytes(b"not a datagram of ours")
        bridge.send_bytes(b"DXVL\x09" + good[5:])
        bridge.send_bytes(good[:12] + b"\x00" * (p.MAX_DATAGRAM + 1))
        stranger.sendto(good, bridge.remote)
        await asyncio.sleep(0.3)
        proc.terminate()
        stats = (await _line(proc, 10.0))["stats"]
        assert stats["dropped"]["malformed"] == 1
        assert stats["dropped"]["version"] == 1
        assert stats["dropped"]["oversized"] == 1
        assert stats["dropped"]["peer"] == 1
        assert stats["received"] >= 40 and stats["sent"] > 150
        assert await asyncio.wait_for(proc.wait(), 10.0) == 0
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()
        bridge.close()
        stranger.close()


def test_controller_follows_breadcrumbs_over_udp_and_stops_when_they_stop() -> None:
    asyncio.run(asyncio.wait_for(_drive(), 60.0))
