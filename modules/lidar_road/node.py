"""The LIDAR Road Detector node: every scan accumulated, lines published at `rate_hz`.

The vehicle's motion between scans comes from the physical state (speed, yaw rate) over the
scans' stamp difference (thesis 6.5: detections collected over time).
"""

from __future__ import annotations

from pydantic import Field

from modules.lanegeom import LidarCalibration
from modules.lanegeom.calibration_io import calibration_problems, load_calibration_as
from modules.lidar_road.core import LidarRoad, LidarRoadParams, scan_step
from topics.messages import LidarScan
from topics.runtime import FiniteParams, Module

#: Longest scan-to-scan time the vehicle's motion is integrated over (the LMS sends 75 scans/s).


class Params(FiniteParams):
    model_config = {"extra": "forbid"}
    lidar: str = Field("road", description="LIDAR id: reads dex/lidar/<lidar>/scan")
    calibration: str = Field(..., description="LIDAR calibration YAML (lanegeom format)")
    rate_hz: float = Field(10.0, gt=0, description="lines published per second")
    detector: LidarRoadParams = Field(default_factory=LidarRoadParams)


class LidarRoadNode(Module):
    Params = Params

    @classmethod
    def preflight(cls, params: Params) -> list[tuple[str, str]]:
        return [("calibration", why) for why in calibration_problems(params.calibration, LidarCalibration)]

    async def setup(self) -> None:
        self.cal = load_calibration_as(self.params.calibration, LidarCalibration)
        self.core = LidarRoad(self.params.detector)
        self.out = self.output(f"dex/detect/{self.params.detector.name}/lines")
        self.vehicle = self.input("dex/vehicle/state")
        self.last_stamp: int | None = None
        self.last_scan_stamp = 0
        self.on(f"dex/lidar/{self.params.lidar}/scan", self.on_scan)
        self.every(1.0 / self.params.rate_hz, self.publish)

    def on_scan(self, scan: LidarScan) -> None:
        st = self.vehicle.get()
        motion, restart = scan_step(self.last_stamp, scan.stamp,
                                    None if st is None else (st.speed, st.yaw_rate))
        if restart:
            self.core.clear()
        self.last_stamp = scan.stamp
        self.last_scan_stamp = scan.stamp
        self.core.add(scan, self.cal, motion)

    def publish(self) -> None:
        if self.last_stamp is None:
            return
        det = self.core.fit()
        self.out.put(det.report(self.last_scan_stamp, self.params.detector.name, self.params.lidar))
