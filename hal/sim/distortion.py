"""Smooth distortions of the plane: the a priori map's error against the true road, and the
warp of the true road against the RNDF (thesis Figure 28: the map path diverges from the road
because the map was drawn from tree-covered satellite images, section 10.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hal.sim.scenario import MapError, Warp


@dataclass(frozen=True)
class PlaneWarp:
    """A displacement field d(e, n): two sinusoids per axis with seeded directions and phases."""

    amplitude: float
    wavelength: float
    seed: int

    def displacement(self, en: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.amplitude <= 0.0:
            return np.zeros_like(en)
        rng = np.random.default_rng(self.seed)
        out = np.zeros_like(en)
        for axis in range(2):
            for k, frac in enumerate((0.7, 0.3)):
                ang = rng.uniform(0, 2 * np.pi)
                phase = rng.uniform(0, 2 * np.pi)
                lam = self.wavelength * (1.0 if k == 0 else 0.43)
                direction = np.array([np.cos(ang), np.sin(ang)])
                out[:, axis] += frac * self.amplitude * np.sin(2 * np.pi * (en @ direction) / lam + phase)
        return out

    def apply(self, en: NDArray[np.float64]) -> NDArray[np.float64]:
        en = np.asarray(en, float).reshape(-1, 2)
        return en + self.displacement(en)


@dataclass(frozen=True)
class MapDistortion:
    """Offset, rotation and scale about a pivot, then a warp: RNDF -> the map the car believes."""

    error: MapError
    pivot: tuple[float, float]
    seed: int

    def apply(self, en: NDArray[np.float64]) -> NDArray[np.float64]:
        en = np.asarray(en, float).reshape(-1, 2)
        pivot = np.asarray(self.pivot, float)
        t = np.radians(self.error.rotation_deg)
        # Clockwise rotation (heading convention): east' = e cos + n sin, north' = -e sin + n cos.
        rot = np.array([[np.cos(t), np.sin(t)], [-np.sin(t), np.cos(t)]])
        out = (en - pivot) @ rot.T * self.error.scale + pivot + np.asarray(self.error.offset, float)
        return PlaneWarp(self.error.warp.amplitude, self.error.warp.wavelength, self.seed).apply(out)


def true_warp(warp: Warp, seed: int) -> PlaneWarp:
    return PlaneWarp(warp.amplitude, warp.wavelength, seed)
