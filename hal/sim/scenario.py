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

Every error names the file, the line and the value (`ScenarioError`). Every number is finite and
bounded (a value that would hang the ground build or the run is refused, not attempted); the
checks that need the RNDF (the route, the start, the segments) are made by `hal.sim.world.World`
through `Scenario.error`, at the line of the key.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from hal.sim.presets import PRESETS
from hal.sim.yaml_lines import ScenarioError, line_of, load_yaml_with_lines

MAX_DURATION_S = 3600.0  # s; the same cap as `dexlaunch sim run --duration`
# The rig's cameras (hal.sim.rig.DEFAULT_CAMERAS; rig imports this module, so they are named here).
CameraName = Literal["front_left", "front_center", "front_right", "side_left", "side_right"]


class _Strict(BaseModel):
    # No inf or NaN anywhere: pydantic takes them by default and they crash the world far away.
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _ordered(window: tuple[float, float]) -> tuple[float, float]:
    if window[1] < window[0]:
        raise ValueError(f"a dropout is [start, end] with end >= start, got {list(window)}")
    return window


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
    dropouts: list[Annotated[tuple[float, float], AfterValidator(_ordered)]] = Field(
        default_factory=list, description="[start, end] s")
    poor: list[PoorRegion] = Field(default_factory=list)


class Lighting(_Strict):
    sun_azimuth: float = 135.0  # deg from north, clockwise
    sun_elevation: float = Field(40.0, gt=1.0, le=90.0)
    sky: int = Field(235, ge=0, le=255, description="sky brightness, grey level")
    shadow_depth: float = Field(0.45, ge=0.0, le=1.0, description="share of light a shadow removes")


class Ground(_Strict):
    resolution: float = Field(0.04, gt=0.005, le=0.5, description="m per raster cell")
    # Bounded so a typo cannot ask for a raster of hours and gigabytes (100 Mcells is 400 MB).
    margin: float = Field(25.0, ge=5.0, le=200.0, description="m of ground around the route")
    max_cells: int = Field(40_000_000, gt=0, le=100_000_000)


class Route(_Strict):
    lanes: list[str] = Field(default_factory=list)
    mdf: str | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> Route:
        if self.lanes and self.mdf:
            raise ValueError("give either lanes or mdf, not both")
        return self


class Start(_Strict):
    s: float = Field(0.0, ge=0.0, description="m along the route")
    lateral: float = 0.0
    heading_error: float = 0.0


class Seeds(_Strict):
    world: int = Field(1, ge=0)  # numpy's generators take no negative seeds
    gps: int = Field(2, ge=0)
    sensors: int = Field(3, ge=0)


class MountSpec(_Strict):
    x: float | None = None
    y: float | None = None
    z: float | None = Field(None, gt=0.0, le=10.0, description="m above the ground")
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
    duration: float = Field(60.0, gt=0.0, le=MAX_DURATION_S)
    speed: float = Field(5.0, gt=0.0, le=30.0)
    seeds: Seeds = Seeds()
    map_error: MapError = MapError()
    true_warp: Warp = Warp()
    gps: GpsError = GpsError()
    lighting: Lighting = Lighting()
    ground: Ground = Ground()
    pedestrians: int = Field(0, ge=0, le=1000)  # each is drawn in every frame
    cameras: dict[CameraName, CameraSpecY] = Field(default_factory=dict)
    lidar: LidarSpecY = LidarSpecY()
    lane_width: float | None = Field(None, gt=1.0, lt=10.0)
    # Where this file is; not part of the YAML.
    base_dir: str = Field(".", exclude=True)
    path: str = Field("", exclude=True)
    _lines: dict[tuple[str, ...], int] = PrivateAttr(default_factory=dict)

    @field_validator("name")
    @classmethod
    def _file_name(cls, v: str) -> str:
        # Output files are named after it: no folders, no hidden files, nothing a shell mangles.
        if not re.fullmatch(r"[A-Za-z0-9_-][A-Za-z0-9._-]*", v):
            raise ValueError("a name is letters, digits, '.', '_' and '-', not starting with '.' "
                             "(it names the output files)")
        return v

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

    def error(self, loc: tuple[Any, ...], reason: str) -> ScenarioError:
        """A ScenarioError at the line of the key `loc` (line 0, the whole file, for a scenario
        built in code)."""
        return ScenarioError(self.path or "<scenario>", line_of(self._lines, loc) if self._lines else 0, reason)


def load_scenario(path: str | Path, **overrides: object) -> Scenario:
    """Read and validate a scenario YAML; ScenarioError names file, line and value."""
    path = Path(path)
    data, lines = load_yaml_with_lines(path)
    if not isinstance(data, dict):
        raise ScenarioError(path, 1, "a scenario is a YAML mapping (key: value lines)")
    for key in ("base_dir", "path"):  # fields the loader sets: in the file they would be overwritten
        if key in data:
            raise ScenarioError(path, line_of(lines, (key,)), f"{key}: Extra inputs are not permitted")
    data = {**data, **overrides, "base_dir": str(path.parent), "path": str(path)}
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = tuple(err["loc"])
        value = err.get("input")
        shown = f" (got {value!r})" if not isinstance(value, dict | list) else ""
        where = ".".join(str(p) for p in loc if p != "[key]")  # pydantic's marker of a bad dict key
        raise ScenarioError(path, line_of(lines, loc), f"{where}: {err['msg']}{shown}") from None
    for key, rel in (("rndf", sc.rndf), ("route.mdf", sc.route.mdf)):
        if rel and not sc.resolve(rel).is_file():
            loc = tuple(key.split("."))
            raise ScenarioError(path, line_of(lines, loc), f"{key}: no such file {sc.resolve(rel)} (got {rel!r})")
    sc._lines = lines
    return sc


def scenario_from_dict(data: dict, base_dir: str | Path = ".") -> Scenario:
    """A scenario built in code (tests, tools); relative paths resolve against `base_dir`."""
    return Scenario.model_validate({**data, "base_dir": str(base_dir)})
