"""`hal.sick.node:SickNode`: the road LIDAR on the bus (thesis 4.3).

Runs the blocking serial driver in a thread and publishes every scan as a `LidarScan` on
`dex/lidar/<lidar_id>/scan`. The calibration id comes from a lane-geometry LIDAR calibration
YAML (`modules.lanegeom.calibration_io`, thesis Appendix B) when one is given, else "identity".

    python -m topics.runtime hal.sick.node:SickNode --name lidar_road \\
        --params '{"port": "/tmp/lms", "baud": 500000}'
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from hal.sick.driver import DriverConfig, ScanEvent, SickDriver
from topics.messages import LidarScan, ModuleState
from topics.registry import concrete
from topics.runtime import Module

IDENTITY = "identity"


class Params(BaseModel):
    model_config = {"extra": "forbid"}

    port: str = Field(description="serial device (or the emulator's symlink)")
    baud: Literal[9600, 19200, 38400, 500000] = 500000
    address: int = Field(default=0, ge=0, le=127)
    lidar_id: str = "road"
    calibration: str = Field(default="", description="LIDAR calibration YAML; empty = identity")


def calibration_id(path: str) -> str:
    if not path:
        return IDENTITY
    from modules.lanegeom.calibration_io import load_calibration_as
    from modules.lanegeom.lidar import LidarCalibration

    return load_calibration_as(path, LidarCalibration).calibration_id


class SickNode(Module):
    Params = Params

    async def setup(self) -> None:
        p: Params = self.params
        self.calibration_id = calibration_id(p.calibration)
        self.out = self.output(concrete("dex/lidar/*/scan", p.lidar_id))
        self.driver = SickDriver(DriverConfig(port=p.port, baud=p.baud, address=p.address),
                                 clock_ns=self.clock.now_ns)
        self.spawn_thread(self.driver.run, self.stopping, self._publish)
        self.every(1.0, self._report)

    def _publish(self, ev: ScanEvent) -> None:
        s = ev.scan
        self.out.put(LidarScan(
            stamp=max(0, ev.stamp_ns), source=self.name, lidar_id=self.params.lidar_id,
            calibration_id=self.calibration_id, scan_index=s.scan_index or 0,
            ranges=s.ranges_m, flags=s.flags, reflectivity=s.reflectivity))

    def _report(self) -> None:
        d = self.driver
        st = d.stats
        self.state = ModuleState.RUNNING if d.connected else ModuleState.DEGRADED
        self.message = (f"{d.state}; scans {st.scans}, lost {st.scans_lost}, "
                        f"crc {st.parser.get('crc_errors', 0)}, "
                        f"truncated {st.parser.get('truncated', 0)}, bad {st.bad_scans}, "
                        f"resyncs {st.parser.get('resyncs', 0)}, reconnects {st.disconnects}")
