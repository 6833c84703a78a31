"""Small modules the launcher tests run as real processes: one that crashes, one whose event
loop hangs (its heartbeat stops while the process stays alive), one that reads another."""

from __future__ import annotations

import asyncio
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


class ChildrenParams(BaseModel):
    model_config = {"extra": "forbid"}
    exit_after_s: float = 0.0  # 0: keep running; else request_stop after this long


class WithChildren(Module):
    """Starts two `sleep`s, one of them in a session of its own (out of the module's process
    group), prints their pids, and keeps running or exits cleanly, leaving them behind."""

    Params = ChildrenParams

    async def setup(self) -> None:
        import subprocess

        a = subprocess.Popen(["sleep", "300"])
        b = subprocess.Popen(["sleep", "301"], start_new_session=True)
        print(f"children {a.pid} {b.pid}", flush=True)
        if self.params.exit_after_s:
            self.every(self.params.exit_after_s, self._quit)
        self._ticks = 0

    def _quit(self) -> None:
        self._ticks += 1
        if self._ticks > 1:  # `every` calls at once
            self.request_stop()


class LineParams(BaseModel):
    model_config = {"extra": "forbid"}
    length: int = 200_000
    every_s: float = 0.0  # 0: one long line, then short ones; else a line of `length` this often


class LongLines(Module):
    """Prints a line longer than the output pump's limit, then short numbered lines."""

    Params = LineParams

    async def setup(self) -> None:
        print("before", flush=True)
        print("x" * self.params.length, flush=True)
        self._n = 0
        self.every(self.params.every_s or 0.05, self._say)

    def _say(self) -> None:
        self._n += 1
        print("x" * self.params.length if self.params.every_s else f"after {self._n}", flush=True)


class FailingSetup(Module):
    """Raises in setup: it never runs."""

    Params = FaultParams

    async def setup(self) -> None:
        raise RuntimeError("boom in setup")


class ThreadDies(Module):
    """Its device thread raises after `after_s`, as a driver might on an unplug."""

    Params = FaultParams

    async def setup(self) -> None:
        self.spawn_thread(self._device)

    def _device(self) -> None:
        time.sleep(self.params.after_s)
        raise OSError(5, "Input/output error")


class TaskDies(Module):
    """A task of its own (Module.spawn) raises after `after_s`, as a simulator's run loop did."""

    Params = FaultParams

    async def setup(self) -> None:
        self.spawn(self._loop())

    async def _loop(self) -> None:
        await asyncio.sleep(self.params.after_s)
        raise ValueError("scale < 0")
