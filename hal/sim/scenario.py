"""Scenario files: which RNDF, which site preset, how wrong the map and the GPS are, where the
car starts, its route, how long it runs and the seeds (issue 8; thesis section 10).

    name: plumbrook
    rndf: ../../shared/data/rndf/swri_site_visit.rndf     # relative to this file
    preset: plumbrook                                     # nqe | plumbrook | beachwood | quad | farm
    segment_presets: {3: beachwood}                       # optional, per RNDF segment
    route: {lanes: ["1.1", "1.1"]}                        # or {mdf: FILE}
    start: {lateral: 0.0, heading_error: 0.0}             # on the route's first lane
    duration: 60.0                                        # s
    speed: 5.0                                            # m/s
    seeds: {world: 1, gps: 2, sensors: 3}
    map_error: {offset: [1.2, -0.8], rotation_deg: 0.6, scale: 1.003, warp: {amplitude: 0.8, wavelength: 60}}
    true_warp: {amplitude: 0.0, wavelength: 80}
    gps: {bias: [0.3, 0.2], walk: 0.05, noise: 0.08, dropouts: [[20, 24]], poor: [{center: [0, 0], radius: 30, noise: 0.5, walk: 0.3}]}
    lighting: {sun_azimuth: 135, sun_elevation: 35, sky: 235}
    ground: {resolution: 0.04, margin: 25}
    cameras: {front_center: {mount: {pitch: -6}}}         # overrides of hal.sim.rig

Every error names the file, the line and the value (`ScenarioError`).
"""

from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from hal.sim.presets import PRESETS
from hal.sim.yaml_lines import ScenarioError, line_of, load_yaml_with_lines


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Warp(_Strict):
    """A smooth displacement of the plane: sum of two sinusoids per axis, seeded phases."""

    amplitude: float = Field(0.0, ge=0.0, description="m, peak displacement")
    wavelength: float = Field(80.0, gt=1.0, description="m")


class MapError(_Strict):
    """How the a priori map differs from the true road (thesis Figure 28: a map drawn from
    tree-covered satellite images)."""

    offset: tuple[float, float] = (0.0, 0.0)  # east, north, m
    rotation_deg: float = 0.0  # about the route's first point, clockwise
    scale: float = Field(1.0, gt=0.5, lt=2.0)
    warp: Warp = Warp()


class PoorRegion(_Strict):
    center: tuple[float, float]
    radius: float = Field(gt=0.0)
    noise: float = Field(0.5, ge=0.0)
    walk: float = Field(0.3, ge=0.0)


class GpsError(_Strict):
    """GPS error: bias as a random walk, white noise, dropouts, regions of poor signal."""

    bias: tuple[float, float] = (0.0, 0.0)  # initial east, north bias, m
    walk: float = Field(0.03, ge=0.0, description="m per sqrt(s) of the bias random walk")
    noise: float = Field(0.05, ge=0.0, description="m, white noise per fix")
    dropouts: list[tuple[float, float]] = Field(default_factory=list, description="[start, end] s")
    poor: list[PoorRegion] = Field(default_factory=list)


class Lighting(_Strict):
    sun_azimuth: float = 135.0  # deg from north, clockwise
    sun_elevation: float = Field(40.0, gt=1.0, le=90.0)
    sky: int = Field(235, ge=0, le=255, description="sky brightness, grey level")
    shadow_depth: float = Field(0.45, ge=0.0, le=1.0, description="share of light a shadow removes")


class Ground(_Strict):
    resolution: float = Field(0.04, gt=0.005, le=0.5, description="m per raster cell")
    margin: float = Field(25.0, ge=5.0, description="m of ground around the route")
    max_cells: int = Field(40_000_000, gt=0)


class Route(_Strict):
    lanes: list[str] = Field(default_factory=list)
    mdf: str | None = None


class Start(_Strict):
    s: float = Field(0.0, ge=0.0, description="m along the route")
    lateral: float = 0.0
    heading_error: float = 0.0


class Seeds(_Strict):
    world: int = 1
    gps: int = 2
    sensors: int = 3


class MountSpec(_Strict):
    x: float | None = None
    y: float | None = None
    z: float | None = None
    pitch: float | None = None
    roll: float | None = None
    yaw: float | None = None


class CameraSpecY(_Strict):
    lens_mm: float | None = Field(None, gt=0.5, lt=100.0)
    mount: MountSpec = MountSpec()


class LidarSpecY(_Strict):
    mount: MountSpec = MountSpec()
    meet_ground: float | None = Field(None, gt=1.0, lt=60.0)


class Scenario(_Strict):
    name: str = "scenario"
    rndf: str
    preset: str = "plumbrook"
    segment_presets: dict[int, str] = Field(default_factory=dict)
    route: Route = Route()
    start: Start = Start()
    duration: float = Field(60.0, gt=0.0)
    speed: float = Field(5.0, gt=0.0, le=30.0)
    seeds: Seeds = Seeds()
    map_error: MapError = MapError()
    true_warp: Warp = Warp()
    gps: GpsError = GpsError()
    lighting: Lighting = Lighting()
    ground: Ground = Ground()
    pedestrians: int = Field(0, ge=0)
    cameras: dict[str, CameraSpecY] = Field(default_factory=dict)
    lidar: LidarSpecY = LidarSpecY()
    lane_width: float | None = Field(None, gt=1.0, lt=10.0)
    # Where this file is; not part of the YAML.
    base_dir: str = Field(".", exclude=True)
    path: str = Field("", exclude=True)

    @field_validator("preset")
    @classmethod
    def _known_preset(cls, v: str) -> str:
        if v not in PRESETS:
            raise ValueError(f"unknown preset {v!r}; known: {', '.join(sorted(PRESETS))}")
        return v

    @field_validator("segment_presets")
    @classmethod
    def _known_presets(cls, v: dict[int, str]) -> dict[int, str]:
        for seg, name in v.items():
            if name not in PRESETS:
                raise ValueError(f"segment {seg}: unknown preset {name!r}; known: {', '.join(sorted(PRESETS))}")
        return v

    def resolve(self, relative: str) -> Path:
        """A path of the scenario, relative to the scenario file."""
        p = Path(relative).expanduser()
        return p if p.is_absolute() else Path(self.base_dir) / p

    def preset_for(self, segment: int) -> str:
        return self.segment_presets.get(segment, self.preset)


def load_scenario(path: str | Path, **overrides: object) -> Scenario:
    """Read and validate a scenario YAML; ScenarioError names file, line and value."""
    path = Path(path)
    data, lines = load_yaml_with_lines(path)
    if not isinstance(data, dict):
        raise ScenarioError(path, 1, "a scenario is a YAML mapping (key: value lines)")
    data = {**data, **overrides, "base_dir": str(path.parent), "path": str(path)}
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = tuple(err["loc"])
        value = err.get("input")
        shown = f" (got {value!r})" if not isinstance(value, dict | list) else ""
        where = ".".join(str(p) for p in loc)
        raise ScenarioError(path, line_of(lines, loc), f"{where}: {err['msg']}{shown}") from None
    for key, rel in (("rndf", sc.rndf), ("route.mdf", sc.route.mdf)):
        if rel and not sc.resolve(rel).is_file():
            loc = tuple(key.split("."))
            raise ScenarioError(path, line_of(lines, loc), f"{key}: no such file {sc.resolve(rel)} (got {rel!r})")
    return sc


def scenario_from_dict(data: dict, base_dir: str | Path = ".") -> Scenario:
    """A scenario built in code (tests, tools); relative paths resolve against `base_dir`."""
    return Scenario.model_validate({**data, "base_dir": str(base_dir)})
