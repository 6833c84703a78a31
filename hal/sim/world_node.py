"""`hal.sim.world_node:SimWorld`: the world's own process in a simulated session (issue 8).

At start it builds the scenario's ground raster into the cache (so the camera and LIDAR
processes only map it), then it follows the true pose (dex/truth/pose, ground truth only the
simulator and evaluation read), publishes the true lane around the car on dex/truth/lanes
(hal.sim.truth_lanes) and, when the scenario's duration has passed or the session
stops, scores the drive (hal.sim.evaluate) and prints the scorecard; JSON and the Figure 28
style PNG go to `out_dir`. With `score_detectors`, every detector report on
dex/detect/*/lines is also scored against the truth at its capture pose (hal.sim.detector_score,
as the offline drives score them), and the scorecard gets a line per detector.
"""

from __future__ import annotations

import asyncio
import json
import time
from pathlib import Path

from pydantic import BaseModel, Field

from topics.messages import LineReport, TruePose
from topics.runtime import Module


class SimWorldParams(BaseModel):
    model_config = {"extra": "forbid"}

    scenario: str = Field(description="scenario YAML")
    out_dir: str = Field("/tmp/dexter_sim", description="where the scorecard JSON and PNG go")
    exit_when_scored: bool = Field(
        False, description="exit (code 0) once the scorecard is out; with the manifest's "
                           "`ends_session: true` this ends the whole session")
    score_detectors: bool = Field(
        True, description="score each detector's reports (dex/detect/*/lines) against the truth")


class SimWorld(Module):
    Params = SimWorldParams

    async def setup(self) -> None:
        from hal.sim.ground_cache import load_ground
        from hal.sim.scenario import load_scenario
        from hal.sim.truth_lanes import TrueLaneTracker
        from hal.sim.world import World

        self.world = World(load_scenario(self.params.scenario))
        self.poses: list[TruePose] = []
        self.scored = False
        self.detectors = None
        self._t0 = time.monotonic()
        self.lanes = TrueLaneTracker(self.world)
        self.lanes_out = self.output("dex/truth/lanes")
        self._last_lanes = 0.0
        # Follow the car before building the ground: on a fresh machine that takes seconds, in
        # which the simulated vehicle already drives (the scorecard missed its first 2.7 s).
        self.on("dex/truth/pose", self._on_pose)
        ground = await asyncio.to_thread(load_ground, self.world)
        self.every(1.0, self._check)
        if self.params.score_detectors:
            from hal.sim.detector_score import LiveScores

            self.detectors = LiveScores(self.world, ground, self.poses)  # the same list, growing
            # Optional: a session may run no detectors (manifests/sim.yaml).
            self.on("dex/detect/*/lines", self._on_lines, optional=True)

    def _on_pose(self, pose: TruePose) -> None:
        self.poses.append(pose)
        now = time.monotonic()
        if now - self._last_lanes >= 0.1:  # 10 Hz, the registry's rate for dex/truth/lanes
            self._last_lanes = now
            en = self.world.frame.to_en(pose.latitude, pose.longitude).reshape(2)
            self.lanes_out.put(self.lanes.lanes(pose.stamp, float(en[0]), float(en[1]), pose.heading))

    def _on_lines(self, report: LineReport) -> None:
        if self.detectors is not None and not self.scored:
            self.detectors.report(report)

    async def _check(self) -> None:
        if not self.scored and time.monotonic() - self._t0 >= self.world.scenario.duration:
            await self._score_once()
            if self.params.exit_when_scored:
                self.request_stop()

    async def _score_once(self) -> None:
        self.scored = True  # from here on reports are not scored
        # In a thread: scoring an 80 s drive takes a second or more of CPU, and on a loaded
        # machine the event loop then missed its heartbeats until the watchdog killed the node
        # before it printed the scorecard.
        await asyncio.to_thread(self._score, list(self.poses))

    def _score(self, poses: list[TruePose]) -> None:
        import cv2

        from hal.sim.evaluate import score_poses
        from hal.sim.plot import plot_score

        if not poses:
            print(json.dumps({"scorecard": None, "reason": "no dex/truth/pose received"}), flush=True)
            return
        score = score_poses(self.world, poses)
        out = Path(self.params.out_dir)
        out.mkdir(parents=True, exist_ok=True)
        name = self.world.scenario.name
        cv2.imwrite(str(out / f"{name}.eval.png"), plot_score(score, name))
        card = {"scorecard": name, **score.summary(), "plot": str(out / f"{name}.eval.png")}
        if self.detectors is not None:
            card["detectors"] = self.detectors.summary()
        (out / f"{name}.eval.json").write_text(json.dumps(card))
        print(json.dumps(card), flush=True)
        print(scorecard_text(card), flush=True)
        if card.get("detectors"):
            from hal.sim.detector_score import scores_text

            print("\n".join(scores_text(card["detectors"])), flush=True)

    async def teardown(self) -> None:
        if not self.scored:
            await self._score_once()


def scorecard_text(card: dict) -> str:
    """The scorecard as a person reads it (the JSON line above is for scripts)."""
    exit_s = card.get("first_exit_s")
    first = f"first left the lane at {exit_s:.1f} s" if exit_s is not None else "never left the lane"
    return (f"SCORECARD {card['scorecard']}: in the lane {100 * card['fraction_in_lane']:.0f} % of "
            f"{card['duration_s']:.0f} s ({card['distance_m']:.0f} m); mean |lateral error| "
            f"{card['mean_abs_error_m']:.2f} m = {card['mean_abs_error_lanes']:.2f} lane widths, "
            f"max {card['max_abs_error_m']:.2f} m; {first}. Plot: {card['plot']}")
