"""`hal.sim.vehicle_node:ScenarioVehicle`: the simulated vehicle controller
(hal.sim.vehicle_controller.SimVehicleController) set up from a scenario: the world's local
plane as origin, the scenario's start pose and speed, and its GPS error model (hal.sim.gps:
random-walk bias, noise, scheduled dropouts, regions of poor signal).

It also steers with its GPS, as DEXTER's controller did: a breadcrumb trail is made in the
frame the car believes it is in, so the controller core follows it shifted by the error of
the fix it last reported (`ControllerConfig.steer_on_gps`).

    python -m topics.runtime hal.sim.vehicle_node:ScenarioVehicle --name sim_vehicle \\
        --params '{"scenario": "scenarios/plumbrook.yaml", "send_to": "127.0.0.1:47001"}'
"""

from __future__ import annotations

import numpy as np
from pydantic import ConfigDict, Field

from hal.sim.gps import ControllerGps, GpsModel
from hal.sim.vehicle_controller import SimVehicleController, SimVehicleParams
from hal.vehicle.checks import AddrField, SendAddrField
from topics.runtime import FiniteParams


class ScenarioVehicleParams(FiniteParams):
    model_config = ConfigDict(extra="forbid")

    scenario: str = Field(description="scenario YAML")
    listen: AddrField = Field("127.0.0.1:47000", description="host:port for breadcrumbs")
    send_to: SendAddrField = Field("127.0.0.1:47001", description="host:port of the bridge (physical state)")
    state_hz: float = Field(50.0, gt=0.0, le=1000.0)




class ScenarioVehicle(SimVehicleController):
    Params = ScenarioVehicleParams  # type: ignore[assignment]

    async def setup(self) -> None:
        from hal.sim.scenario import load_scenario
        from hal.sim.world import World

        p: ScenarioVehicleParams = self.params
        world = World(load_scenario(p.scenario))
        e, n, h = world.start_pose()
        lat, lon = world.to_latlon(np.array([[e, n]]))
        sc = world.scenario
        self.params = SimVehicleParams(
            listen=p.listen, send_to=p.send_to, origin=(world.frame.lat0, world.frame.lon0),
            start=(float(lat[0]), float(lon[0]), h), start_speed=0.0, state_hz=p.state_hz, seed=sc.seeds.gps)
        await super().setup()
        core = self.proc.core
        gps = ControllerGps(GpsModel(sc.gps, sc.seeds.gps), lambda: np.array([core.state.x, core.state.y]))
        core.gps = gps  # type: ignore[assignment]
