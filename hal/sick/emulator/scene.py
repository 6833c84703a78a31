"""What the emulated scanner sees: the `ScanSource` interface and two sources - a flat road with
curbs and painted lines (thesis 4.3: the S14 looks down at the road, meeting it about 7 m
ahead), and recorded scans from a file.

A `ScanSource` is any callable `source(scan_index) -> (ranges_m, reflectivity)`: 181 ranges in
metres (NaN = no echo) and 181 reflectivity values 0..255, beam 0 at 45 deg (right), beam 180 at
135 deg (left), 0.5 deg apart. The simulator's world will plug in through the same interface.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

BEAMS = 181
START_DEG = 45.0
STEP_DEG = 0.5


class ScanSource(Protocol):
    def __call__(self, scan_index: int) -> tuple[np.ndarray, np.ndarray]: ...


def beam_azimuths() -> np.ndarray:
    """Azimuth of each beam, radians, 0 = straight ahead, + to the left."""
    return np.radians(START_DEG + STEP_DEG * np.arange(BEAMS) - 90.0)


@dataclass(frozen=True)
class RoadScene:
    """A straight flat road across the scan line; lateral positions in metres, + left."""

    height_m: float = 1.9  # scanner above the road
    pitch_deg: float = 15.2  # down from horizontal: atan(1.9 / 7) - the road 7 m ahead
    road_half_width_m: float = 5.4  # curb faces at +-this
    curb_height_m: float = 0.15
    lines_m: tuple[float, ...] = (-1.8, 1.8)  # painted line centres
    line_width_m: float = 0.12
    asphalt: int = 40
    paint: int = 190
    curb: int = 110
    verge: int = 70
    range_noise_m: float = 0.01
    seed: int = 0
    _az: np.ndarray = field(default_factory=beam_azimuths, repr=False)

    def __call__(self, scan_index: int) -> tuple[np.ndarray, np.ndarray]:
        rng = np.random.default_rng((self.seed, scan_index))
        ranges, refl = road_scan(self, self._az)
        ranges = ranges + rng.normal(0.0, self.range_noise_m, BEAMS)
        refl = np.clip(refl + rng.normal(0.0, 4.0, BEAMS), 0, 255)
        return ranges, refl.astype(np.uint8)


def road_scan(scene: RoadScene, azimuth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pure geometry: the noiseless range and reflectivity of each beam.

    A beam at azimuth a in a plane pitched down by p has direction (forward cos a cos p,
    left sin a, up -cos a sin p); it meets the plane z = -h at t = h / (cos a sin p).
    """
    # A level beam (pitch 0) never meets the road or the verge: range inf ("beyond the range").
    with np.errstate(divide="ignore", invalid="ignore"):
        return _road_scan(scene, azimuth)


def _road_scan(scene: RoadScene, azimuth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    h, w, hc = scene.height_m, scene.road_half_width_m, scene.curb_height_m
    drop = np.cos(azimuth) * np.sin(np.radians(scene.pitch_deg))  # metres down per metre
    side = np.sin(azimuth)
    t_road = h / drop
    y_road = t_road * side
    on_road = np.abs(y_road) <= w
    # off the road: the curb face at |y| = w, or the raised verge behind it
    t_face = w / np.maximum(np.abs(side), 1e-9)
    z_face = h - t_face * drop  # height above the road where the beam crosses the face
    hits_face = ~on_road & (z_face >= 0.0) & (z_face <= hc)
    t_verge = (h - hc) / drop
    ranges = np.where(on_road, t_road, np.where(hits_face, t_face, t_verge))
    refl = np.full(azimuth.shape, float(scene.verge))
    refl[on_road] = scene.asphalt
    for centre in scene.lines_m:
        refl[on_road & (np.abs(y_road - centre) <= scene.line_width_m / 2)] = scene.paint
    refl[hits_face] = scene.curb
    return ranges, refl


@dataclass
class RecordedScans:
    """Scans from an .npz file with arrays `ranges` (N, 181) metres and `reflectivity` (N, 181),
    replayed in a loop."""

    path: Path
    ranges: np.ndarray = field(init=False)
    reflectivity: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        try:
            with np.load(self.path) as f:
                self.ranges = np.asarray(f["ranges"], dtype=np.float64)
                self.reflectivity = np.asarray(f["reflectivity"], dtype=np.uint8)
        except (OSError, KeyError, ValueError) as exc:
            raise ValueError(f"{self.path}: not a recorded scan file ({exc})") from exc
        for name, arr in (("ranges", self.ranges), ("reflectivity", self.reflectivity)):
            if arr.ndim != 2 or arr.shape[1] != BEAMS or len(arr) == 0:
                raise ValueError(f"{self.path}: '{name}' has shape {arr.shape}, "
                                 f"expected (N, {BEAMS}) with N >= 1")

    def __call__(self, scan_index: int) -> tuple[np.ndarray, np.ndarray]:
        i = scan_index % len(self.ranges)
        return self.ranges[i], self.reflectivity[i]
