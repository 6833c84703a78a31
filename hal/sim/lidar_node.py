"""`hal.sim.lidar_node:SimLidar`: the simulated road LIDAR behind a real serial line (thesis
4.3). Scans of the world at the true pose (dex/truth/pose) are served by the SICK LMS291-S14
emulator (hal.sick.emulator) on a pseudo-terminal, so the real driver node (hal.sick.node)
reads them exactly as it would read the device.

    python -m topics.runtime hal.sim.lidar_node:SimLidar --name sim_lidar \\
        --params '{"scenario": "scenarios/nqe.yaml", "link": "/tmp/dexter_lms"}'
"""

from __future__ import annotations

import threading

from pydantic import BaseModel, Field

from topics.runtime import Module


class SimLidarParams(BaseModel):
    model_config = {"extra": "forbid"}

    scenario: str = Field(description="scenario YAML")
    link: str = Field(description="symlink the emulator creates for its pty (the driver's port)")
    seed: int | None = Field(None, description="sensor noise seed (default: the scenario's)")


class SimLidar(Module):
    Params = SimLidarParams

    async def setup(self) -> None:
        from hal.sick.emulator.runner import Emulator
        from hal.sim.ground_cache import load_ground
        from hal.sim.lidar import LidarSim, ScanFeed
        from hal.sim.rig import lidar_calibration
        from hal.sim.scenario import load_scenario
        from hal.sim.world import World

        world = World(load_scenario(self.params.scenario))
        sc = world.scenario
        sim = LidarSim(world, load_ground(world), lidar_calibration(sc),
                       sc.seeds.sensors if self.params.seed is None else self.params.seed)
        truth = self.input("dex/truth/pose", timeout=1.0)
        lock = threading.Lock()

        def pose():
            with lock:
                p = truth.get()
            if p is None:
                return None
            en = world.frame.to_en(p.latitude, p.longitude).reshape(2)
            return float(en[0]), float(en[1]), float(p.heading)

        self.emulator = Emulator(self.params.link, source=ScanFeed(sim, pose)).start()

    async def teardown(self) -> None:
        self.emulator.stop()
