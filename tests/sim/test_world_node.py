"""The world node follows the car from its start, even while it builds the ground raster (a
fresh machine's first run builds it for seconds, and the simulated vehicle already drives)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from hal.sim.runner import run_lockstep
from hal.sim.scenario import load_scenario
from hal.sim.world import World
from tests.conftest import REPO, wait_until
from topics.bus import ENV_BUS, BusConfig


def test_poses_during_the_ground_build_are_scored(hub, tmp_path: Path, shared_data: Path) -> None:
    bus, ep = hub
    scen = tmp_path / "short.yaml"
    text = (REPO / "scenarios" / "plumbrook.yaml").read_text()
    scen.write_text(text.replace("../../shared/data/rndf/", f"{shared_data}/rndf/")
                    .replace("duration: 80.0", "duration: 60.0").replace("name: plumbrook", "name: short"))
    poses = run_lockstep(World(load_scenario(scen)), duration=30.0).poses
    status = bus.latest("dex/status/sim_world", timeout=5.0)
    pub = bus.publisher("dex/truth/pose")
    env = dict(os.environ) | {ENV_BUS: BusConfig(connect=[ep]).to_json(),
                              "DEXTER_SIM_CACHE": str(tmp_path / "cache")}  # empty: it must build
    proc = subprocess.Popen(
        [sys.executable, "-m", "topics.runtime", "hal.sim.world_node:SimWorld", "--name", "sim_world",
         "--params", json.dumps({"scenario": str(scen), "out_dir": str(tmp_path / "out"),
                                 "score_detectors": False})],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert pub.wait_matched(30), "the world node never subscribed to the poses"
        # From its subscription on, until it is up (it publishes its first status when its setup,
        # the ground build included, is done):
        sent_before_running = 0
        deadline = time.monotonic() + 60
        while status.get() is None and time.monotonic() < deadline:
            pub.put(poses[sent_before_running % len(poses)])
            sent_before_running += 1
            time.sleep(0.02)
        assert status.get() is not None, "the world node never came up"
        # Few or none: it subscribed only after its setup (or the build was too quick to tell).
        assert sent_before_running >= 50, f"only {sent_before_running} poses during the ground build"
        proc.send_signal(signal.SIGTERM)  # it scores at shutdown
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
    card = json.loads(next(ln for ln in out.splitlines() if ln.startswith('{"scorecard"')))
    # Every pose published while it built the ground was followed.
    assert card["samples"] >= sent_before_running, (card["samples"], sent_before_running)
    assert wait_until(lambda: (tmp_path / "out" / "short.eval.json").exists(), 5)
