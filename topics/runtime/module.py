"""The base of every DEXTER module: one OS process, typed inputs and outputs, a 1 Hz status.

A module declares (thesis 5.1, 8.2.1; DESIGN.md "Bus semantics"):
- inputs: latest-value readers with a timeout (the registry's, overridden per input);
- outputs: typed publishers;
- parameters: a pydantic model, validated before the process starts;
- a periodic `step` (DEXTER ran at 10 Hz) and/or per-message handlers.

It holds a liveliness token `dex/alive/<computer>/<name>` and publishes `ModuleStatus` on
`dex/status/<name>` at 1 Hz; the status is also the heartbeat the launcher's watchdog watches,
so it comes from the event loop itself: a blocked loop stops it.
"""

from __future__ import annotations

import asyncio
import inspect
import logging
import os
import signal
import threading
import time
import traceback
from collections.abc import Awaitable, Callable
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict

from topics import registry
from topics.bus import STATS, Bus, LatestReader, Publisher
from topics.clock import Clock
from topics.messages import Clock as ClockMsg
from topics.messages import ModuleState, ModuleStatus
from topics.runtime.event_input import EventInput
from topics.runtime.status import CpuMeter, rss_mb

log = logging.getLogger("topics.runtime")

ALIVE_PREFIX = "dex/alive"


class FiniteParams(BaseModel):
    """Base of module parameter models: every float is finite, so a JSON `Infinity` or a YAML
    `.inf` in a manifest or `--params` is refused with the field named instead of run (an
    infinite RANSAC cutoff made Rake Edge report each fit twice)."""

    model_config = ConfigDict(allow_inf_nan=False)


class NoParams(BaseModel):
    model_config = {"extra": "forbid"}


def alive_key(computer: str, name: str) -> str:
    return f"{ALIVE_PREFIX}/{computer or 'local'}/{name}"


async def on_schedule(period_s: float, tick: Callable[[], Awaitable[Any]]) -> None:
    """Await `tick()` every `period_s` s on an absolute schedule, for ever: a slow tick does not
    make the rate drift, and after an overrun (a blocked loop) the missed ticks are skipped, not
    caught up with in a burst."""
    nxt = time.monotonic()
    while True:
        await tick()
        nxt += period_s
        delay = nxt - time.monotonic()
        if delay < 0:
            nxt = time.monotonic()
            delay = 0
        await asyncio.sleep(delay)


class Module:
    Params: ClassVar[type[BaseModel]] = NoParams
    #: Where an error in a handler or step ends the process (the launcher then restarts it).
    EXIT_ON_ERROR: ClassVar[bool] = False
    STATUS_PERIOD_S: ClassVar[float] = 1.0

    def __init__(
        self,
        name: str,
        params: BaseModel | dict[str, Any] | None = None,
        bus: Bus | None = None,
        *,
        computer: str = "",
        remaps: dict[str, str] | None = None,
        timeouts: dict[str, float] | None = None,
        restarts: int = 0,
        clock: Clock | None = None,
    ) -> None:
        self.name = name
        self.params: Any = (
            params if isinstance(params, BaseModel) else self.Params.model_validate(params or {})
        )
        self.bus = bus
        self.computer = computer
        self.remaps = remaps or {}
        self.timeouts = timeouts or {}
        self.restarts = restarts
        self.clock = clock or Clock()
        self.state = ModuleState.STARTING
        self.message = ""
        self.errors = 0
        self.stopping = threading.Event()  # for threads started with spawn_thread
        self.thread_failed = False  # a spawned thread or task raised before the stop: exit 1
        self._outputs: list[Publisher] = []
        self._inputs: list[LatestReader[Any] | EventInput] = []
        self._optional: set[int] = set()  # id() of inputs whose staleness does not degrade
        self._tasks: list[asyncio.Task[Any]] = []
        self._threads: list[threading.Thread] = []
        self._stop: asyncio.Event | None = None
        self._started = time.monotonic()
        self._heartbeat = 0

    # ---- declarations, called from setup() ---------------------------------------------------
    def key(self, key: str) -> str:
        return self.remaps.get(key, key)

    def output(self, key: str) -> Publisher:
        pub = self._bus.publisher(self.key(key), registry.lookup(key).model)
        self._outputs.append(pub)
        return pub

    def _timeout(self, key: str, real: str, timeout: float | None) -> float:
        """An input's read timeout: the manifest's `timeouts`, else `timeout`, else the
        registry's default for the topic."""
        t = self.timeouts.get(key, self.timeouts.get(real, timeout))
        return registry.lookup(key).timeout_s if t is None else t

    def _watch(self, inp: LatestReader[Any] | EventInput, optional: bool) -> None:
        self._inputs.append(inp)
        if optional:
            self._optional.add(id(inp))

    def input(self, key: str, timeout: float | None = None, optional: bool = False) -> LatestReader[Any]:
        """The latest-value reader of `key`. A stale input makes the module DEGRADED unless it
        is `optional` (one the module works without, e.g. the detectors' road context); either
        way it is listed in the status's `stale_inputs`."""
        real = self.key(key)
        reader = self._bus.latest(real, self._timeout(key, real, timeout), registry.lookup(key).model)
        self._watch(reader, optional)
        return reader

    def on(self, key: str, handler: Callable[[Any], Any], maxlen: int | None = None,
           timeout: float | None = None, optional: bool = False) -> None:
        """Call `handler(msg)` for each message of `key`, in order (`maxlen` bounds the queue;
        frames keep only the newest). The wait has the input's read timeout, as for `input`:
        while none arrives for longer, the input is stale and each timeout is counted. Topics
        whose registry timeout is 0 (control events) have none unless `timeout` gives one."""
        real = self.key(key)
        sub = self._bus.subscriber(real, registry.lookup(key).model, maxlen)
        t = self._timeout(key, real, timeout)
        watched = EventInput(real, t, sub) if t > 0 else None
        if watched is not None:
            self._watch(watched, optional)
        nxt = watched.next if watched is not None else sub.next

        async def pump() -> None:
            while True:
                msg = await nxt()
                if msg is None:
                    return
                await self._call(handler, msg)

        self.spawn(pump())

    def every(self, period_s: float, fn: Callable[[], Any]) -> None:
        if period_s <= 0:
            raise ValueError(f"{self.name}: period must be > 0 s, not {period_s}")

        self.spawn(on_schedule(period_s, lambda: self._call(fn)))

    def spawn(self, coro: Awaitable[Any]) -> asyncio.Task[Any]:
        """A task of the module; if it raises before the stop, the module ends with code 1
        (like a failed `spawn_thread`): a simulated controller whose run loop died stayed
        RUNNING and sent nothing, silently."""
        task = asyncio.ensure_future(coro)
        self._tasks.append(task)
        task.add_done_callback(self._task_done)
        return task

    def _task_done(self, task: asyncio.Task[Any]) -> None:
        if task.cancelled() or self.stopping.is_set() or task.exception() is None:
            return
        exc = task.exception()
        self.errors += 1
        self.message = f"task failed: {type(exc).__name__}: {exc}"
        log.error("%s: task %s failed", self.name, task.get_coro(), exc_info=exc)
        self.thread_failed = True
        self.request_stop()

    def spawn_thread(self, fn: Callable[..., Any], *args: Any) -> threading.Thread:
        """A daemon thread for blocking device I/O; it should return once `self.stopping` is set."""

        try:
            loop: asyncio.AbstractEventLoop | None = asyncio.get_running_loop()
        except RuntimeError:
            loop = None

        def body() -> None:
            try:
                fn(*args)
            except Exception:  # noqa: BLE001 - report it, then end the module
                self.errors += 1
                self.message = traceback.format_exc(limit=3).strip().splitlines()[-1]
                log.exception("%s: thread %s failed", self.name, getattr(fn, "__name__", fn))
                if not self.stopping.is_set() and loop is not None:
                    # Its device thread is gone, so the module is alive but useless (a SICK
                    # node whose driver died on an unplug kept its status and no scans). It
                    # ends with code 1 instead, and the launcher restarts it by its policy.
                    self.thread_failed = True
                    loop.call_soon_threadsafe(self.request_stop)

        th = threading.Thread(target=body, name=f"{self.name}-{getattr(fn, '__name__', 'thread')}",
                              daemon=True)
        self._threads.append(th)
        th.start()
        return th

    # ---- hooks -------------------------------------------------------------------------------
    @classmethod
    def preflight(cls, params: Any) -> list[tuple[str, str]]:
        """What this module needs of the computer it is about to start on (a calibration file,
        say), checked by `dexlaunch up` for the modules it starts before it starts any: a list
        of (parameter, problem); none by default. `params` is the validated Params model."""
        return []

    async def setup(self) -> None:
        """Declare inputs, outputs, handlers and periodic steps."""

    async def teardown(self) -> None:
        """Release devices; called once on shutdown."""

    # ---- running -----------------------------------------------------------------------------
    @property
    def _bus(self) -> Bus:
        if self.bus is None:
            self.bus = Bus()
        return self.bus

    async def _call(self, fn: Callable[..., Any], *args: Any) -> None:
        try:
            out = fn(*args)
            if inspect.isawaitable(out):
                await out
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # noqa: BLE001 - one bad step must not kill the module
            self.errors += 1
            self.message = f"{type(exc).__name__}: {exc}"
            log.exception("%s: error in %s", self.name, getattr(fn, "__name__", fn))
            if self.EXIT_ON_ERROR:
                self.request_stop()

    def request_stop(self) -> None:
        if self._stop is not None:
            self._stop.set()

    def status(self) -> ModuleStatus:
        self._heartbeat += 1
        _rec, dropped, malformed = STATS.snapshot()
        stale_readers = [r for r in self._inputs if r.stale]
        stale = [r.key for r in stale_readers]
        state = self.state
        if state == ModuleState.RUNNING and any(id(r) not in self._optional for r in stale_readers):
            state = ModuleState.DEGRADED
        return ModuleStatus(
            stamp=self.clock.now_ns(), source=self.name, module=self.name,
            computer=self.computer, pid=os.getpid(), state=state, heartbeat=self._heartbeat,
            uptime=time.monotonic() - self._started, restarts=self.restarts,
            output_rates={p.key: round(p.sample_rate(), 3) for p in self._outputs},
            stale_inputs=stale, dropped=dropped, malformed=malformed,
            timeouts={r.key: r.timeouts for r in self._inputs if r.timeouts},
            cpu_percent=round(self._cpu.sample(), 2), rss_mb=round(rss_mb(), 1),
            message=self.message,
        )

    async def _status_loop(self, pub: Publisher) -> None:
        # On an absolute schedule, so the heartbeat stays at 1 Hz however long status() takes.
        async def beat() -> None:
            pub.put(self.status())

        await on_schedule(self.STATUS_PERIOD_S, beat)

    async def run(self) -> None:
        """Set up, run until SIGTERM/SIGINT or request_stop(), then shut down cleanly."""
        self._stop = asyncio.Event()
        self._cpu = CpuMeter()
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGTERM, signal.SIGINT):
            try:
                loop.add_signal_handler(sig, self._stop.set)
            except (NotImplementedError, RuntimeError, ValueError):
                pass  # not the main thread (tests run modules in threads)
        bus = self._bus
        token = None
        clock_sub = bus.subscriber("dex/clock", ClockMsg, maxlen=1)
        self.spawn(self._feed_clock(clock_sub))
        status_pub = bus.publisher(f"dex/status/{self.name}", ModuleStatus)
        try:
            await self.setup()
            # The token once setup is done: it is what the launcher and `ps` take as "running",
            # so it must mean the module's inputs and outputs exist (a slow setup is bounded by
            # the launcher's startup_s instead).
            token = bus.token(alive_key(self.computer, self.name))
            self.state = ModuleState.RUNNING
            self.spawn(self._status_loop(status_pub))
            await self._stop.wait()
        finally:
            self.state = ModuleState.STOPPING
            self.stopping.set()
            for t in self._tasks:
                t.cancel()
            await asyncio.gather(*self._tasks, return_exceptions=True)
            try:
                await self.teardown()
            finally:
                for th in self._threads:
                    th.join(timeout=2.0)
                self.state = ModuleState.STOPPED
                try:
                    status_pub.put(self.status())
                    if token is not None:
                        token.undeclare()
                except Exception:  # noqa: BLE001 - the session may already be gone
                    pass

    async def _feed_clock(self, sub: Any) -> None:
        while True:
            msg = await sub.next()
            if msg is None:
                return
            self.clock.on_clock(msg)
