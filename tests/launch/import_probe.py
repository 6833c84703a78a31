"""A module that notes which process imported it: the test of who checks a manifest's entries
(`dexlaunch up` leaves that to its zygote; the launcher never imports a module's code)."""

from __future__ import annotations

import os
from pathlib import Path

from pydantic import BaseModel

from dexlaunch.supervisor.zygote import ZYGOTE_NAME
from topics.runtime import Module

PROBE_VAR = "DEX_IMPORT_PROBE"
KILL_ZYGOTE_VAR = "DEX_IMPORT_PROBE_KILL_ZYGOTE"  # set: a zygote that imports this dies

if path := os.environ.get(PROBE_VAR):
    with open(path, "a") as f:
        f.write(f"{os.getpid()}\n")
if os.environ.get(KILL_ZYGOTE_VAR) and Path("/proc/self/comm").read_text().strip() == ZYGOTE_NAME:
    os._exit(3)


class ProbeParams(BaseModel):
    model_config = {"extra": "forbid"}
    level: int = 1


class Probe(Module):
    Params = ProbeParams

    async def setup(self) -> None:
        self.every(1.0, lambda: None)
