"""The manifest's schema (thesis 5.1, DEXLAUNCH: "launch the correct software on each computer").

One declarative table, like openpilot's process_config: computers, modules (entry point,
computer, parameters, timeouts, remaps, restart policy, watchdog, environment) and recorders.
Parsing (this file, `load.py`) is separate from acting (`dexlaunch.supervisor`), as in ros2 launch.
"""

from __future__ import annotations

import re
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator

NAME = r"^[A-Za-z][A-Za-z0-9_\-]*$"  # one Zenoh key chunk: no '/', '*', '?', '$', '#'
ENTRY = r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$"
_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic)/(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.\-]+):(\d+)$")
RECORDER_ENTRY = "logs.recorder:Recorder"


_ENV_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _env_name(name: str) -> str:
    if not _ENV_NAME.fullmatch(name):
        raise ValueError("not a valid environment variable name ([A-Za-z_][A-Za-z0-9_]*)")
    return name


def _env_value(value: str) -> str:
    if "\0" in value:
        raise ValueError("an environment variable's value cannot hold a NUL character")
    return value


# A module's environment: what os.execve and the zygote's fork accept, checked here, not there.
Env = dict[Annotated[str, AfterValidator(_env_name)], Annotated[str, AfterValidator(_env_value)]]


class Strict(BaseModel):
    # No infinities or NaN in any float: `grace_s: 1e999` (YAML reads it as text, pydantic as
    # inf) would otherwise mean "wait forever".
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


def check_endpoint(ep: str, *, allow_any_port: bool) -> str:
    m = _ENDPOINT.match(ep)
    if not m:
        raise ValueError(f"endpoint {ep!r} is not of the form tcp/HOST:PORT")
    port = int(m.group(3))
    if not (0 < port < 65536 or (allow_any_port and port == 0)):
        raise ValueError(f"endpoint {ep!r}: port must be 1..65535 (a known port)")
    return ep


def endpoint_host(ep: str) -> str:
    return ep.split("/", 1)[1].rsplit(":", 1)[0]


class Restart(Strict):
    """What to do when a module's process ends (openpilot restarts always; we choose)."""

    policy: Literal["never", "on-failure", "always"] = "on-failure"
    max_restarts: int = Field(default=5, ge=0, description="restarts allowed within window_s")
    window_s: float = Field(default=60.0, gt=0)
    backoff_s: float = Field(default=0.5, ge=0, description="delay of the first restart")
    backoff_max_s: float = Field(default=10.0, ge=0, description="the delay doubles up to this")


class Computer(Strict):
    name: str = Field(pattern=NAME)
    hostnames: list[str] = Field(default_factory=list, description="names `up` recognises")
    listen: list[str] = Field(min_length=1, description="the launcher's router endpoints")
    connect: list[str] | None = Field(
        default=None, description="launchers to reach; default: the other computers' listen")
    shm: bool = Field(default=True, description="shared memory between processes of this host")

    @field_validator("listen")
    @classmethod
    def _listen(cls, v: list[str]) -> list[str]:
        return [check_endpoint(ep, allow_any_port=False) for ep in v]

    @field_validator("connect")
    @classmethod
    def _connect(cls, v: list[str] | None) -> list[str] | None:
        return None if v is None else [check_endpoint(ep, allow_any_port=False) for ep in v]


class ModuleSpec(Strict):
    name: str = Field(pattern=NAME)
    entry: str = Field(pattern=ENTRY, description="package.module:Class, never a shell string")
    computer: str
    params: dict[str, object] = Field(default_factory=dict)
    timeouts: dict[str, float] = Field(default_factory=dict, description="input topic -> s")
    remap: dict[str, str] = Field(default_factory=dict, description="topic -> topic")
    restart: Restart = Field(default_factory=Restart)
    watchdog_s: float | None = Field(
        default=3.0, description="kill and restart when the heartbeat stops this long; null = off")
    startup_s: float = Field(default=20.0, gt=0, description="time allowed to the first heartbeat")
    env: Env = Field(default_factory=dict)
    nice: int = Field(
        default=0, ge=0, le=19,
        description="lower CPU priority (Unix nice 0-19), e.g. for modules that may lag on a "
                    "shared machine")
    ends_session: bool = Field(
        default=False,
        description="when this module exits with code 0, the launcher stops the whole session "
                    "(a simulation that ends with its scorecard)")

    @field_validator("timeouts")
    @classmethod
    def _positive(cls, v: dict[str, float]) -> dict[str, float]:
        for k, t in v.items():
            if t <= 0:
                raise ValueError(f"timeout of {k!r} must be > 0 s, not {t}")
        return v

    @field_validator("watchdog_s")
    @classmethod
    def _watchdog(cls, v: float | None) -> float | None:
        if v is not None and v < 0:
            raise ValueError(f"watchdog_s must be >= 0 (0 or null = off), not {v}")
        return v or None


class Recorder(Strict):
    """A recorder placed on a computer; it becomes the module `name` (logs issue)."""

    computer: str
    name: str | None = Field(default=None, pattern=NAME)
    topics: list[str] = Field(default_factory=list, description="globs to record; [] = all")
    exclude: list[str] = Field(default_factory=list)
    dir: str = Field(default="logs", description="batch folders go here")
    params: dict[str, object] = Field(default_factory=dict, description="other recorder params")
    restart: Restart = Field(default_factory=Restart)
    watchdog_s: float | None = 3.0

    def as_module(self) -> ModuleSpec:
        return ModuleSpec(
            name=self.name or f"recorder_{self.computer}", entry=RECORDER_ENTRY,
            computer=self.computer, restart=self.restart, watchdog_s=self.watchdog_s,
            params={**self.params, "topics": self.topics, "exclude": self.exclude,
                    "out_dir": self.dir})


class Defaults(Strict):
    """Settings every module gets unless it says otherwise (merged in before validation)."""

    restart: Restart = Field(default_factory=Restart)
    watchdog_s: float | None = 3.0
    startup_s: float = 20.0
    env: Env = Field(default_factory=dict)


class Manifest(Strict):
    session: str = Field(pattern=NAME)
    multicast: bool = Field(default=False, description="Zenoh multicast scouting; off by default")
    grace_s: float = Field(default=5.0, ge=0, description="SIGTERM to SIGKILL on shutdown")
    defaults: Defaults = Field(default_factory=Defaults)
    computers: list[Computer] = Field(min_length=1)
    modules: list[ModuleSpec] = Field(default_factory=list)
    recorders: list[Recorder] = Field(default_factory=list)

    def all_modules(self) -> list[ModuleSpec]:
        return [*self.modules, *(r.as_module() for r in self.recorders)]

    def computer(self, name: str) -> Computer:
        for c in self.computers:
            if c.name == name:
                return c
        raise KeyError(name)

    def launcher_connect(self, comp: Computer) -> list[str]:
        """Where the launcher of `comp` dials: explicit, or the other computers' routers."""
        if comp.connect is not None:
            return comp.connect
        return [ep for c in self.computers if c.name != comp.name for ep in c.listen
                if endpoint_host(ep) not in ("0.0.0.0", "[::]")]
