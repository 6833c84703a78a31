"""Messages of the runtime itself: module status, clock, and control topics."""

from __future__ import annotations

from enum import StrEnum
from typing import ClassVar

from pydantic import Field

from topics.messages.base import Message


class ModuleState(StrEnum):
    STARTING = "starting"
    RUNNING = "running"
    DEGRADED = "degraded"  # running, but an input is stale
    STOPPING = "stopping"
    STOPPED = "stopped"
    FAILED = "failed"


class ModuleStatus(Message):
    """Published by every module at 1 Hz; also its heartbeat for the launcher's watchdog."""

    SCHEMA: ClassVar[str] = "dex.ModuleStatus"
    module: str
    computer: str = ""
    pid: int = 0
    state: ModuleState = ModuleState.RUNNING
    heartbeat: int = Field(default=0, ge=0, description="increments on every status")
    uptime: float = Field(default=0.0, description="s since the process started")
    restarts: int = Field(default=0, ge=0)
    output_rates: dict[str, float] = Field(default_factory=dict, description="topic -> Hz")
    stale_inputs: list[str] = Field(default_factory=list)
    dropped: dict[str, int] = Field(default_factory=dict, description="topic -> messages dropped")
    malformed: dict[str, int] = Field(default_factory=dict, description="topic -> bad payloads")
    timeouts: dict[str, int] = Field(default_factory=dict, description="input -> reads that timed out")
    cpu_percent: float = Field(default=0.0, description="% of one core")
    rss_mb: float = 0.0
    message: str = ""


class Clock(Message):
    """Log time published by playback; `stamp` is the current log time (ns)."""

    SCHEMA: ClassVar[str] = "dex.Clock"
    rate: float = Field(default=1.0, ge=0.0)
    paused: bool = False


class LogCommand(StrEnum):
    START = "start"
    STOP = "stop"


class LogControl(Message):
    """Starts or stops every recorder of the session at once (thesis 5.1 batches)."""

    SCHEMA: ClassVar[str] = "dex.LogControl"
    command: LogCommand
    batch: str = ""


class LaunchCommand(StrEnum):
    ATTACH = "attach"  # an attached copy takes over the module's slot
    RELEASE = "release"  # the attached copy is gone: the owner restarts its own


class LaunchControl(Message):
    """Asks the launcher that owns `module` to yield its slot (dexlaunch attach)."""

    SCHEMA: ClassVar[str] = "dex.LaunchControl"
    command: LaunchCommand
    module: str
    holder: str = Field(default="", description="who holds the slot: host:pid")
