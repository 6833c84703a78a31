"""Developing a module against a log: play with its recorded outputs excluded, run it live; it
recomputes them from the played inputs, on log time (thesis 5.1)."""

from __future__ import annotations

import json
import os
import sys
import threading
from pathlib import Path

from logs.merge import merge
from logs.replay import replay_metadata, run_replay, write_outputs
from tests.conftest import wait_until
from tests.logs.conftest import DEX, T0, Statuses, synthetic_log
from tests.logs.sample_modules import Scaler
from topics import codec
from topics.bus import ENV_BUS, BusConfig
from topics.messages import LineReport

SCALED, SUMMARY = "dex/detect/scaled/lines", "dex/detect/summary/lines"


def test_live_module_recomputes_excluded_outputs_on_log_time(hub, procs, tmp_path: Path) -> None:
    bus, ep = hub
    inputs = synthetic_log(tmp_path / "in.mcap", seconds=3, hz=50)
    # a "recorded" log: the inputs and the outputs of the module with gain 2
    res = run_replay(Scaler, [str(inputs)], params={"gain": 2.0})
    outs = tmp_path / "outs.mcap"
    write_outputs(res.outputs, str(outs), replay_metadata("scaler", [str(inputs)], {}))
    recorded = tmp_path / "recorded.mcap"
    merge([inputs, outs], str(recorded))

    got: dict[str, list[LineReport]] = {SCALED: [], SUMMARY: []}
    lock = threading.Lock()

    def on(sample) -> None:
        msg = codec.decode(LineReport, sample.payload.to_bytes())
        with lock:
            got[str(sample.key_expr)].append(msg)

    subs = [bus.session.declare_subscriber(k, on) for k in (SCALED, SUMMARY)]
    statuses = Statuses(bus, "scaler")
    env = dict(os.environ, **{ENV_BUS: BusConfig(connect=[ep]).to_json()})
    live = procs([sys.executable, "-m", "topics.runtime", "tests.logs.sample_modules:Scaler",
                  "--name", "scaler", "--params", json.dumps({"gain": 3.0})], env=env)
    assert wait_until(lambda: len(statuses) >= 1, 20)
    with lock:
        got[SUMMARY].clear()  # steps before playback ran on wall time
    play = procs([*DEX, "play", str(recorded), "--connect", ep, "--delay", "0.5",
                  "--exclude", "dex/detect/scaled/**", "dex/detect/summary/**"])
    code, _out, err = play.finish(60)
    assert code == 0, err
    assert wait_until(lambda: len(got[SCALED]) >= 150, 5)
    live.proc.terminate()
    live.proc.wait(10)
    for s in subs:
        s.undeclare()
    # every report was recomputed by the live module (gain 3), none came from the log (gain 2)
    scaled = got[SCALED]
    assert len(scaled) == 150
    assert all(abs(m.fits[0].c - 3.0 * (-1.8 + 0.01 * m.stamp)) < 1e-9 for m in scaled)
    # its periodic step ran on log time: the clock the player published
    on_log_time = [m.stamp for m in got[SUMMARY] if T0 <= m.stamp <= T0 + 4 * 10**9]
    assert len(on_log_time) >= 15
