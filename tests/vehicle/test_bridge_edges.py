"""VehicleBridge at the edges of the wire protocol: trails the controller would refuse are never
sent (the bridge checks them with the protocol's own rules), and a published heading is always
in [0, 360)."""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import replace

import numpy as np
import pytest

from hal.vehicle import protocol as p
from hal.vehicle.convert import breadcrumbs_to_wire, state_from_wire, wrap_heading
from tests.conftest import REPO, free_port, wait_until
from tests.vehicle.paths import crumbs, curve_xy
from topics.bus import ENV_BUS, BusConfig
from topics.messages import Breadcrumbs

N = 50
LAT = np.linspace(29.44591, 29.4469, N)
LON = np.full(N, -98.60703)
SPEED = np.full(N, 3.0)

#: Trails the bus model accepts but the wire protocol refuses, with the decoder's reason.
BAD = {
    "nan_lat": (dict(latitude=np.r_[LAT[:-1], np.nan]), "non-finite point values"),
    "inf_speed": (dict(speed_limit=np.r_[SPEED[:-1], np.inf]), "non-finite point values"),
    "neg_speed": (dict(speed_limit=-SPEED), "negative speed limit"),
    "lat_out": (dict(latitude=LAT + 100), "latitude/longitude out of range"),
    "lon_out": (dict(longitude=LON - 100), "latitude/longitude out of range"),
    "wide": (dict(lane_width=500.0), "field 'lane_width' = 500.0 is outside 0.1..100.0"),
    "inf_width": (dict(lane_width=math.inf), "field 'lane_width' = inf is outside 0.1..100.0"),
    "neg_segment": (dict(segment_id=-1), "field 'segment' = -1 is out of range"),
    "neg_lane": (dict(lane_id=-1), "field 'lane' = -1 is out of range"),
}


def _trail(stamp: int = 1, **change: object) -> Breadcrumbs:
    fields: dict[str, object] = dict(latitude=LAT, longitude=LON, speed_limit=SPEED)
    return Breadcrumbs(stamp=stamp, source="test", **{**fields, **change})


# -- pure: the encoder refuses exactly what the decoder refuses ---------------------------------
@pytest.mark.parametrize("name", sorted(BAD))
def test_encoder_refuses_each_trail_the_decoder_refuses_with_its_reason(name: str) -> None:
    change, reason = BAD[name]
    wire = breadcrumbs_to_wire(_trail(**change))
    with pytest.raises(p.ProtocolError) as info:
        p.encode_breadcrumbs(wire, 1)
    assert (info.value.kind, info.value.reason) == ("malformed", reason)
    # ...and it is the decoder's verdict on those very bytes, not a second copy of the rules.
    with pytest.raises(p.ProtocolError) as decoded:
        p.breadcrumbs_from_body(p.breadcrumbs_body(wire))
    assert decoded.value.reason == reason


def test_encoder_refuses_ids_msgpack_cannot_carry() -> None:
    trail = crumbs(curve_xy(), 5.0)
    for bad in (replace(trail, path_id=2**64), replace(trail, stamp=-1), replace(trail, segment_id=2**70)):
        with pytest.raises(p.ProtocolError, match="out of range"):
            p.encode_breadcrumbs(bad, 1)


@pytest.mark.parametrize(("wire", "published"), [
    (-1e-300, 0.0), (-0.0, 0.0), (0.0, 0.0), (360.0, 0.0), (-360.0, 0.0), (-90.0, 270.0),
    (450.0, 90.0), (-1e-14, 0.0),
])
def test_wrap_heading_is_in_0_360(wire: float, published: float) -> None:
    h = wrap_heading(wire)
    assert 0.0 <= h < 360.0 and h == pytest.approx(published, abs=1e-9)


def test_state_from_wire_never_gives_360() -> None:
    for h in (-1e-300, -5e-324, -1e-17, np.nextafter(0.0, -1.0), -360.0, 720.0):
        got = state_from_wire(p.WireState(stamp=1, latitude=29.4, longitude=-98.6, heading=float(h)))
        assert 0.0 <= got.heading < 360.0, (h, got.heading)


# -- the bridge process on a real bus and real UDP ----------------------------------------------
def _bridge(ep: str, listen: int, controller: int) -> subprocess.Popen[str]:
    env = {**os.environ, ENV_BUS: BusConfig(connect=[ep]).to_json()}
    params = {"listen": f"127.0.0.1:{listen}", "controller": f"127.0.0.1:{controller}"}
    return subprocess.Popen([sys.executable, "-m", "topics.runtime", "hal.vehicle.bridge:VehicleBridge",
                             "--name", "vehicle_bridge", "--params", json.dumps(params)], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _stop(proc: subprocess.Popen[str]) -> str:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        out, _ = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate(timeout=5)
    return out


@pytest.fixture
def controller() -> Iterator[socket.socket]:
    """The vehicle controller's end: a real UDP socket the bridge sends to and hears from."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(0.05)
    yield s
    s.close()


def _drain(sock: socket.socket) -> list[bytes]:
    got = []
    while True:
        try:
            got.append(sock.recv(65536))
        except TimeoutError:
            return got


def test_bridge_never_sends_a_trail_the_controller_would_refuse(hub, controller: socket.socket) -> None:
    bus, ep = hub
    proc = _bridge(ep, free_port(), controller.getsockname()[1])
    status = bus.latest("dex/status/vehicle_bridge", timeout=5.0)
    pub = bus.publisher("dex/vehicle/breadcrumbs")
    out = ""
    try:
        assert wait_until(lambda: status.get() is not None, 20), "the bridge did not come up"
        assert pub.wait_matched(10)
        bad = [_trail(**change) for change, _ in BAD.values()] * 3  # a burst, well under a second
        pub.put(_trail(stamp=1))
        for m in bad:
            pub.put(m)
        pub.put(_trail(stamp=2))
        last_reason = BAD["neg_lane"][1]
        want = f"sent 2, received 0, lost 0, dropped: none, unsendable {len(bad)} (last: {last_reason})"
        assert wait_until(lambda: status.get().message == want, 10), status.get().message
        datagrams = _drain(controller)
        decoded = [p.decode(d) for d in datagrams]  # raises on any datagram the controller refuses
        assert [f.sequence for f, _ in decoded] == [1, 2]  # no gap: refused trails use no number
        assert [m.stamp for _, m in decoded] == [1, 2]
    finally:
        out = _stop(proc)
    warnings = [line for line in out.splitlines() if "not sent" in line]
    assert 1 <= len(warnings) <= 3, out  # 27 refusals in a burst: logged at most once a second
    assert f"last: {BAD['nan_lat'][1]}" in warnings[0], warnings


def test_bridge_publishes_a_tiny_negative_heading_as_zero(hub, controller: socket.socket) -> None:
    bus, ep = hub
    listen = free_port()
    proc = _bridge(ep, listen, controller.getsockname()[1])
    status = bus.latest("dex/status/vehicle_bridge", timeout=5.0)
    states = bus.subscriber("dex/vehicle/state", maxlen=100)
    try:
        assert wait_until(lambda: status.get() is not None, 20), "the bridge did not come up"
        headings = [-1e-300, -5e-324, -90.0, 359.5]
        got: list[float] = []
        for seq, h in enumerate(headings, start=1):
            state = p.WireState(stamp=seq, latitude=29.4, longitude=-98.6, heading=h)
            controller.sendto(p.encode_state(state, seq), ("127.0.0.1", listen))
            time.sleep(0.02)

        def collect() -> bool:
            while (m := states.try_next()) is not None:
                got.append(m.heading)
            return len(got) >= len(headings)

        assert wait_until(collect, 10), got
        assert got == [0.0, 0.0, 270.0, 359.5]
    finally:
        _stop(proc)
