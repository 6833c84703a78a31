"""GPS error of the simulated car (thesis 10.1, 10.2, 10.4: poor GPS on the quad, at the farm
and in Plum Brook's woods): a bias that drifts as a random walk, white noise, dropouts (dead
reckoning: `gps_ok` is false and the error drifts faster) and circular regions where the walk and the noise grow.

Pure and deterministic: `GpsModel.step(t, true_en)` with a seeded generator.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hal.sim.scenario import GpsError


@dataclass
class GpsFix:
    en: NDArray[np.float64]  # believed east, north, m
    ok: bool
    bias: NDArray[np.float64]


@dataclass
class GpsModel:
    config: GpsError
    seed: int
    _rng: np.random.Generator = field(init=False)
    _bias: NDArray[np.float64] = field(init=False)
    _last_t: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._bias = np.asarray(self.config.bias, float).copy()

    def _conditions(self, en: NDArray[np.float64]) -> tuple[float, float]:
        walk, noise = self.config.walk, self.config.noise
        for r in self.config.poor:
            if np.hypot(*(en - np.asarray(r.center))) <= r.radius:
                walk, noise = max(walk, r.walk), max(noise, r.noise)
        return walk, noise

    def dropped(self, t: float) -> bool:
        return any(a <= t < b for a, b in self.config.dropouts)

    def step(self, t: float, true_en: NDArray[np.float64]) -> GpsFix:
        """The fix at time `t` (s, increasing) for the true position."""
        true_en = np.asarray(true_en, float)
        walk, noise = self._conditions(true_en)
        dt = 0.0 if self._last_t is None else max(0.0, t - self._last_t)
        self._last_t = t
        # Draw every step, dropout or not, so the sequence depends on time only.
        step = self._rng.normal(0.0, 1.0, 2) * walk * np.sqrt(dt)
        white = self._rng.normal(0.0, 1.0, 2) * noise
        self._bias = self._bias + step
        if self.dropped(t):
            # Dead reckoning: no fix noise, but the error drifts three times as fast.
            self._bias = self._bias + 2.0 * step
            return GpsFix(true_en + self._bias, False, self._bias.copy())
        return GpsFix(true_en + self._bias + white, True, self._bias.copy())


class ControllerGps:
    """This model behind the interface hal.sim.vehicle_controller.ControllerCore expects of its
    GPS error (`advance(dt)`, `sample()`, `ok`), so the controller reports the scenario's GPS."""

    def __init__(self, model: GpsModel, position) -> None:  # position: () -> true (east, north)
        self.model, self.position, self.t = model, position, 0.0
        self.bias = np.zeros(2)
        self.error = np.zeros(2)  # believed - true of the last reported fix

    @property
    def ok(self) -> bool:
        return not self.model.dropped(self.t)

    def advance(self, dt: float) -> None:
        self.t += dt

    def sample(self) -> tuple[NDArray[np.float64], float, bool]:
        true_en = np.asarray(self.position(), float)
        fix = self.model.step(self.t, true_en)
        self.bias = fix.bias
        self.error = fix.en - true_en
        return self.error.copy(), 0.0, fix.ok
