"""QA findings on the vehicle link: parameters and options refused before anything starts, a
socket that cannot be bound ends a process with one line, oversized map responses cut to fit,
failed sends counted, trail shapes checked, wrap-safe sequence numbers, finite map exits."""

from __future__ import annotations

import asyncio
import json
import math
import os
import signal
import socket
import subprocess
import sys
import tracemalloc
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from hal.sim.vehicle_controller import GpsErrorParams, SimVehicleParams
from hal.sim.vehicle_node import ScenarioVehicleParams
from hal.vehicle import protocol as p
from hal.vehicle.bridge import BridgeParams
from hal.vehicle.convert import breadcrumbs_to_wire
from hal.vehicle.link import Link, Receiver
from hal.vehicle.mapper import MapperServer, MapService
from hal.vehicle.mapper_protocol import MapQuery, encode_query, response_from_body
from modules.roadnet import RoadGraph, load_rndf
from tests.conftest import DATA, REPO, stop_process, wait_until
from topics.bus import ENV_BUS, BusConfig
from topics.messages import Breadcrumbs

ORIGIN = "29.446,-98.607"
START = "29.44591,-98.60703,0"
SIM = {"listen": "127.0.0.1:0", "send_to": "127.0.0.1:9", "origin": [29.446, -98.607],
       "start": [29.44591, -98.60703, 0.0]}


@pytest.fixture
def held() -> Iterator[socket.socket]:
    """A UDP port in use: binding it again fails with EADDRINUSE."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    yield s
    s.close()


def _run(args: list[str], env: dict[str, str] | None = None, timeout: float = 30) -> subprocess.CompletedProcess[str]:
    """A CLI that should refuse or fail at once; a timeout means it ran instead (a failure)."""
    return subprocess.run([sys.executable, *args], cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=timeout)


def _module(entry: str, params: dict, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return _run(["-m", "topics.runtime", entry, "--name", "qa", "--params", json.dumps(params)], env=env)


def _bus_env(ep: str) -> dict[str, str]:
    return {**os.environ, ENV_BUS: BusConfig(connect=[ep]).to_json()}


# -- 1, 2, 3: a socket that cannot be bound: one line, exit 1, teardown safe ---------------------
def test_mapper_cli_port_in_use_is_one_line_and_exit_1(held: socket.socket) -> None:
    port = held.getsockname()[1]
    r = _run(["-m", "hal.vehicle.mapper", "--rndf", str(DATA / "rndf" / "swri_site_visit.rndf"),
              "--listen", f"127.0.0.1:{port}", "--peer", "127.0.0.1:0"])
    assert r.returncode == 1, r.stderr
    assert r.stderr.strip().splitlines() == [f"mapper: cannot bind 127.0.0.1:{port}: Address already in use"]


@pytest.mark.parametrize("entry", ["hal.vehicle.bridge:VehicleBridge",
                                   "hal.sim.vehicle_controller:SimVehicleController"])
def test_module_port_in_use_exits_1_with_one_error_and_safe_teardown(hub, held: socket.socket, entry: str) -> None:
    _bus, ep = hub
    listen = f"127.0.0.1:{held.getsockname()[1]}"
    params = {**SIM, "listen": listen} if "sim" in entry else {"listen": listen, "controller": "127.0.0.1:9"}
    r = _module(entry, params, env=_bus_env(ep))
    out = r.stdout + r.stderr
    assert r.returncode == 1, out
    assert f"cannot bind {listen}: Address already in use" in out
    assert "Traceback" not in out and "AttributeError" not in out, out


# -- 2, 3, 7: parameters refused when loaded ----------------------------------------------------
@pytest.mark.parametrize("params", [
    {"peers": ["garbage"]}, {"peers": ["127.0.0.1:70000"]}, {"controller": "127.0.0.1:0"},
    {"listen": "bogus"},
])
def test_bridge_params_refuse_bad_addresses(params: dict) -> None:
    with pytest.raises(ValidationError):
        BridgeParams.model_validate(params)


@pytest.mark.parametrize("change", [
    {"listen": "bogus"}, {"send_to": "127.0.0.1:0"}, {"peers": ["nope"]}, {"gps": {"nosie": 1}},
    {"origin": [math.nan, -98.607]}, {"origin": [100.0, 0.0]}, {"origin": [29.0, 181.0]},
    {"start": [100.0, 500.0, math.inf]}, {"start": [29.44591, -98.60703, math.inf]},
    {"start": [30.5, -98.60703, 0.0]},  # 100+ km from the origin: off the local plane
    {"start_speed": math.inf}, {"start_speed": 1e308}, {"timeout_s": math.inf},
    {"gps": {"noise": math.inf}}, {"gps": {"dropout_rate": 100, "dropout_mean_s": -1}},
    {"gps": {"bias_walk": -1}},
])
def test_sim_vehicle_params_refuse_bad_values(change: dict) -> None:
    with pytest.raises(ValidationError):
        SimVehicleParams.model_validate({**SIM, **change})


def test_sim_vehicle_params_take_good_values() -> None:
    p_ = SimVehicleParams.model_validate({**SIM, "peers": ["127.0.0.1:0"], "gps": {"noise": 0.3}})
    assert p_.gps.noise == 0.3 and p_.gps.dropout_mean_s == 2.0


@pytest.mark.parametrize("change", [{"listen": "bogus"}, {"send_to": "127.0.0.1:0"}, {"send_to": "x:70000"}])
def test_scenario_vehicle_params_refuse_bad_addresses(change: dict) -> None:
    with pytest.raises(ValidationError):
        ScenarioVehicleParams.model_validate({"scenario": "s.yaml", **change})


# -- 4: GPS error bounds --------------------------------------------------------------------------
@pytest.mark.parametrize("bad", [dict(dropout_mean_s=-1.0), dict(dropout_rate=-0.1), dict(noise=math.nan),
                                 dict(heading_noise=-1.0), dict(dropout_drift=math.inf), dict(nosie=1.0)])
def test_gps_error_params_are_bounded(bad: dict) -> None:
    with pytest.raises(ValueError):
        GpsErrorParams(**bad)


# -- 5: the controller CLI and encode_state -------------------------------------------------------
@pytest.mark.parametrize(("change", "named"), [
    ({"--start": "nan,nan,0"}, "nan"), ({"--gps": '{"noise": 1e400}'}, "noise"),
    ({"--origin": "100,0"}, "100"), ({"--start-speed": "inf"}, "inf"),
    ({"--start": "29.44591,-98.60703,inf"}, "inf"), ({"--start-speed": "1e308"}, "1e308"),
    ({"--send-to": "127.0.0.1:0"}, "port 0"), ({"--gps": '{"nosie": 1}'}, "nosie"),
    ({"--timeout": "nan"}, "nan"),
])
def test_controller_cli_refuses_bad_values_with_rc_2(change: dict[str, str], named: str) -> None:
    opts = {"--send-to": "127.0.0.1:9", "--origin": ORIGIN, "--start": START, **change}
    r = _run(["-m", "hal.sim.vehicle_controller", *[x for kv in opts.items() for x in kv]])
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert named in r.stderr and "Traceback" not in r.stderr, r.stderr


@pytest.mark.parametrize("bad", [dict(latitude=math.nan), dict(heading=math.inf), dict(speed=math.nan),
                                 dict(longitude=-math.inf)])
def test_encode_state_refuses_non_finite_values(bad: dict) -> None:
    state = p.WireState(**{"stamp": 1, "latitude": 29.4, "longitude": -98.6, "heading": 0.0, **bad})
    with pytest.raises(ValueError):
        p.encode_state(state, 1)


# -- 6: oversized map responses -------------------------------------------------------------------
def _bigexits_rndf(path: Path, exits: int = 900) -> Path:
    lat0, lon0 = 29.446, -98.607
    lines = ["RNDF_name\tqa", "num_segments\t2", "num_zones\t0", "format_version\t1.0", "creation_date\t1-Jan-26",
             "segment\t1", "num_lanes\t1", "lane\t1.1", "num_waypoints\t2", "lane_width\t12"]
    lines += [f"exit\t1.1.2\t2.1.{k}" for k in range(1, exits + 1)]
    lines += [f"1.1.1\t{lat0:.6f}\t{lon0:.6f}", f"1.1.2\t{lat0 + 0.0006:.6f}\t{lon0:.6f}", "end_lane", "end_segment",
              "segment\t2", "num_lanes\t1", "lane\t2.1", f"num_waypoints\t{exits}", "lane_width\t12"]
    lines += [f"2.1.{k}\t{lat0 + 0.0007 + k * 0.00005:.6f}\t{lon0 + 0.0001:.6f}" for k in range(1, exits + 1)]
    lines += ["end_lane", "end_segment", "end_file"]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_mapper_cuts_an_oversized_response_to_fit(tmp_path: Path) -> None:
    service = MapService(RoadGraph(load_rndf(_bigexits_rndf(tmp_path / "big.rndf"))))
    length = service.graph.lanes[(1, 1)].length

    async def main() -> None:
        client = Link(("127.0.0.1", 0), None, [("127.0.0.1", 0)], [p.MsgType.MAP_RESPONSE])
        caddr = await client.open()
        server = MapperServer(service, ("127.0.0.1", 0), [caddr])
        client.remote = await server.open()
        try:
            client.send_bytes(encode_query(MapQuery(1, 1, 1, length - 49.9, length, 0.05), client.next_sequence()))
            got = await client.recv(3.0)
            assert got is not None, "the oversized response was not sent"
            r = response_from_body(got.message)
            assert r.truncated and 1 <= len(r.latitude) < 999 and r.s_to < length
            assert got.sequence == 1
            client.send_bytes(encode_query(MapQuery(2, 1, 1, r.s_to, length, 0.05), client.next_sequence()))
            got = await client.recv(3.0)
            assert got is not None and got.sequence == 2  # no number used up by a response never sent
            rest = response_from_body(got.message)
            assert rest.query_id == 2 and rest.s_from == pytest.approx(r.s_to)
            assert server.answered == 2 and server.cut >= 1
        finally:
            server.close()
            client.close()

    asyncio.run(asyncio.wait_for(main(), 10))


def test_mapper_bounds_the_points_before_making_them(tmp_path: Path) -> None:
    lat0, lon0 = 29.0, -98.6
    rndf = tmp_path / "long.rndf"
    rndf.write_text("\n".join([
        "RNDF_name\tqa", "num_segments\t1", "num_zones\t0", "segment\t1", "num_lanes\t1", "lane\t1.1",
        "num_waypoints\t2", "lane_width\t12", f"1.1.1\t{lat0:.6f}\t{lon0:.6f}",
        f"1.1.2\t{lat0 + 0.5:.6f}\t{lon0:.6f}", "end_lane", "end_segment", "end_file"]) + "\n")
    service = MapService(RoadGraph(load_rndf(rndf)))
    length = service.graph.lanes[(1, 1)].length
    assert length > 50_000  # 1e6 points at 0.05 m: 8 MB a float64 array
    tracemalloc.start()
    try:
        r = service.answer(MapQuery(1, 1, 1, 0.0, length, 0.05))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert r.truncated and len(r.latitude) == p.MAX_POINTS
    assert peak < 2_000_000, peak


# -- 7: failed sends ------------------------------------------------------------------------------
def test_failed_sends_are_counted_as_send_errors_not_sent() -> None:
    async def main() -> None:
        link = Link(("127.0.0.1", 0), ("255.255.255.255", 9), [], [])  # no SO_BROADCAST: EACCES
        await link.open()
        try:
            link.send_bytes(b"x")
            assert link.stats.as_dict()["send_errors"] == 1
            assert link.stats.sent == 0
        finally:
            link.close()

    asyncio.run(asyncio.wait_for(main(), 10))


def test_bridge_status_shows_send_errors(hub) -> None:
    bus, ep = hub
    params = {"listen": "127.0.0.1:0", "controller": "255.255.255.255:9"}
    proc = subprocess.Popen([sys.executable, "-m", "topics.runtime", "hal.vehicle.bridge:VehicleBridge", "--name",
                             "qa_bridge", "--params", json.dumps(params)], cwd=REPO, env=_bus_env(ep),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    status = bus.latest("dex/status/qa_bridge", timeout=5.0)
    pub = bus.publisher("dex/vehicle/breadcrumbs")
    try:
        assert wait_until(lambda: status.get() is not None, 20), "the bridge did not come up"
        assert pub.wait_matched(10)
        n = 5
        lat = np.linspace(29.44591, 29.4469, n)
        pub.put(Breadcrumbs(stamp=1, source="qa", latitude=lat, longitude=np.full(n, -98.607),
                            speed_limit=np.full(n, 3.0)))
        want = "sent 0, received 0, lost 0, dropped: none, send errors 1"
        assert wait_until(lambda: status.get().message == want, 10), status.get().message
    finally:
        stop_process(proc)


def test_controller_cli_stats_show_send_errors() -> None:
    proc = subprocess.Popen([sys.executable, "-m", "hal.sim.vehicle_controller", "--send-to", "255.255.255.255:9",
                             "--origin", ORIGIN, "--start", START], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        assert "listening" in json.loads(proc.stdout.readline())  # bounded by the wait below
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=5)
    stats = json.loads(out.strip().splitlines()[-1])["stats"]
    assert stats["sent"] == 0 and stats["send_errors"] >= 1, (stats, err)
    assert proc.returncode == 0, err


# -- 8: trail shapes ------------------------------------------------------------------------------
def test_trail_of_2d_arrays_is_unsendable_with_its_shape() -> None:
    msg = Breadcrumbs(stamp=1, source="qa", latitude=np.linspace(29.4, 29.5, 50),
                      longitude=np.full((25, 2), -98.6), speed_limit=np.full(50, 3.0))
    with pytest.raises(p.ProtocolError) as info:
        p.encode_breadcrumbs(breadcrumbs_to_wire(msg), 1)
    assert info.value.kind == "malformed" and "1-D" in info.value.reason and "(25, 2)" in info.value.reason


# -- 9: sequence numbers --------------------------------------------------------------------------
PEER = ("127.0.0.1", 5000)


def _state(seq: int) -> bytes:
    return p.encode_state(p.WireState(1, 29.4, -98.6, 0.0), seq)


def test_sequence_check_is_wrap_safe() -> None:
    r = Receiver([PEER], [p.MsgType.STATE])
    got = [r.feed(_state(seq), PEER, t) is not None
           for seq, t in [(0xFFFFFFFE, 0.0), (0, 0.01), (0xFFFFFFFF, 0.02), (1, 0.03)]]
    assert got == [True, True, False, True]  # 0xFFFFFFFF was overtaken by 0
    assert r.stats.lost == 1 and r.stats.dropped["stale"] == 1


def test_a_repeated_datagram_stays_stale_while_the_peer_is_heard() -> None:
    r = Receiver([PEER], [p.MsgType.STATE])
    accepted = sum(r.feed(_state(10), PEER, i * 0.01) is not None for i in range(300))
    assert accepted == 1 and r.stats.dropped["stale"] == 299
    assert r.feed(_state(10), PEER, 2.99 + 1.5) is not None  # after a second of silence: a restart


# -- 10: map response exits -----------------------------------------------------------------------
@pytest.mark.parametrize("s", [math.nan, math.inf, -math.inf, True])
def test_map_response_refuses_non_finite_or_bool_exit_positions(s: object) -> None:
    body = {"query": 1, "status": 0, "segment": 1, "lane": 1, "s_from": 0.0, "s_to": 1.0, "length": 1.0,
            "lat": p.pack_array(np.array([29.4])), "lon": p.pack_array(np.array([-98.6])),
            "lane_width": 3.6, "speed_limit": 0.0, "exits": [[s, "1.1.2", "2.1.1"]]}
    response_from_body({**body, "exits": [[0.5, "1.1.2", "2.1.1"]]})  # the same body with a good exit
    with pytest.raises(p.ProtocolError) as info:
        response_from_body(body)
    assert info.value.kind == "malformed"
