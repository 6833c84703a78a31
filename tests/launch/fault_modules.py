"""Small modules the launcher tests run as real processes: one that crashes, one whose event
loop hangs (its heartbeat stops while the process stays alive), one that reads another."""

from __future__ import annotations

import os
import time

from pydantic import BaseModel

from topics.messages import LineReport
from topics.runtime import Module


class FaultParams(BaseModel):
    model_config = {"extra": "forbid"}
    after_s: float = 0.3
    code: int = 3
    say: str = ""  # printed just before the exit (a result line)


class Crasher(Module):
    """Exits with `code` `after_s` after its setup: a crash loop under any restart policy."""

    Params = FaultParams

    async def setup(self) -> None:
        self.every(self.params.after_s, self.crash)
        self._first = True

    def crash(self) -> None:
        if self._first:  # `every` calls at once; crash on the next tick
            self._first = False
            return
        if self.params.say:
            print(self.params.say, flush=True)
        os._exit(self.params.code)


class Hanger(Module):
    """Blocks its own event loop `after_s` after setup: alive, but no more heartbeats."""

    Params = FaultParams

    async def setup(self) -> None:
        self.every(self.params.after_s, self.hang)
        self._first = True

    def hang(self) -> None:
        if self._first:
            self._first = False
            return
        time.sleep(3600)


class ListenerParams(BaseModel):
    model_config = {"extra": "forbid"}
    key: str = "dex/detect/ticker/lines"
    rate_hz: float = 20.0


class Listener(Module):
    """Reads the newest report of `key` and republishes its fits on dex/detect/listener/lines."""

    Params = ListenerParams

    async def setup(self) -> None:
        self.inp = self.input(self.params.key)
        self.out = self.output("dex/detect/listener/lines")
        self.every(1.0 / self.params.rate_hz, self.step)

    def step(self) -> None:
        msg = self.inp.get()
        if msg is not None:
            self.out.put(LineReport(stamp=msg.stamp, source=self.name, fits=msg.fits))
