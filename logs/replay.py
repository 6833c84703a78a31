"""Deterministic replay of one module against a log, like openpilot's process_replay (thesis 5.1).

The module's own class runs unchanged on a `ReplayBus`: `input()` readers, `on()` handlers and
`output()` publishers are served from the log in lockstep, and `every()` steps fire on log time,
all driven by a `ManualClock`. Nothing sleeps and nothing reads the wall clock, so a run is as
fast as the module and two runs write byte-identical files.

Events are ordered by log time; at equal times log messages come before steps, and steps in the
order they were declared. A latest-value input is stale when its newest value is older, in log
time, than the input's timeout, exactly as live.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from logs.mcapfile import McapLogWriter
from logs.meta import schema_json
from logs.reader import LogReader, merged
from logs.select import glob_match
from topics import codec, registry
from topics.clock import ManualClock
from topics.messages import Message
from topics.runtime import Module


@dataclass
class Output:
    topic: str
    log_time: int
    stamp: int
    schema: str
    data: bytes


class ReplayPublisher:
    def __init__(self, key: str, model: type[Message], sink: list[Output], clock: ManualClock):
        self.key, self.model, self._sink, self._clock = key, model, sink, clock
        self.count = 0
        self.rate_hz = 0.0

    def put(self, msg: Message) -> None:
        if not isinstance(msg, self.model):
            raise TypeError(f"{self.key} carries {self.model.__name__}, not {type(msg).__name__}")
        self._sink.append(Output(self.key, self._clock.now_ns(), msg.stamp, msg.SCHEMA,
                                 codec.encode(msg)))
        self.count += 1

    def sample_rate(self) -> float:
        return self.rate_hz

    def close(self) -> None:
        pass


class ReplayLatest:
    """A latest-value reader whose age is measured in log time."""

    def __init__(self, key: str, model: type[Message], timeout: float, clock: ManualClock):
        self.key, self.model, self.timeout, self._clock = key, model, timeout, clock
        self.timeouts = 0
        self.updates = 0
        self._value: Message | None = None
        self._arrived = 0

    def deliver(self, msg: Message) -> None:
        self._value, self._arrived = msg, self._clock.now_ns()
        self.updates += 1

    @property
    def age(self) -> float | None:
        return None if self._value is None else (self._clock.now_ns() - self._arrived) / 1e9

    @property
    def stale(self) -> bool:
        age = self.age
        return age is None or age > self.timeout

    def get(self) -> Message | None:
        if self.stale:
            self.timeouts += 1
            return None
        return self._value

    def close(self) -> None:
        pass


@dataclass
class _Handler:
    key: str
    model: type[Message]
    fn: Callable[[Any], Any]


@dataclass
class _Step:
    period_ns: int
    fn: Callable[[], Any]
    due: int = 0


@dataclass
class ReplayBus:
    """What a Module needs of `topics.bus.Bus`, served from a log and captured into outputs."""

    clock: ManualClock
    outputs: list[Output] = field(default_factory=list)
    readers: list[ReplayLatest] = field(default_factory=list)
    handlers: list[_Handler] = field(default_factory=list)
    steps: list[_Step] = field(default_factory=list)
    malformed: int = 0

    def publisher(self, key: str, model: type[Message] | None = None) -> ReplayPublisher:
        return ReplayPublisher(key, model or registry.lookup(key).model, self.outputs, self.clock)

    def latest(self, key: str, timeout: float | None = None,
               model: type[Message] | None = None) -> ReplayLatest:
        t = registry.lookup(key).timeout_s if timeout is None else timeout
        r = ReplayLatest(key, model or registry.lookup(key).model, t, self.clock)
        self.readers.append(r)
        return r

    def subscriber(self, key: str, handler: Callable[[Any], Any],
                   model: type[Message] | None = None) -> None:
        self.handlers.append(_Handler(key, model or registry.lookup(key).model, handler))

    def wants(self, topic: str) -> bool:
        return any(glob_match(r.key, topic) for r in self.readers) or any(
            glob_match(h.key, topic) for h in self.handlers)

    def close(self) -> None:
        pass


@dataclass
class ReplayResult:
    outputs: list[Output]
    inputs: int
    steps: int
    errors: int
    malformed: int
    damage: list[str]
    #: log time where a damaged input's readable part ends and the replay stopped (None: ran
    #: to the end of whole inputs)
    stopped_at: int | None = None


class Replay:
    """Runs `module_cls` against `files` in lockstep on log time."""

    def __init__(self, module_cls: type[Module], files: list[str], *, name: str = "",
                 params: dict[str, Any] | None = None, remaps: dict[str, str] | None = None,
                 timeouts: dict[str, float] | None = None) -> None:
        self.files = files
        self.clock = ManualClock(0)
        self.bus = ReplayBus(self.clock)
        self.module = module_cls(name or module_cls.__name__, params or {}, self.bus,  # type: ignore[arg-type]
                                 remaps=remaps, timeouts=timeouts, clock=self.clock)
        # The runtime's on()/every() are asyncio tasks on wall time; in replay they are events
        # of the log timeline instead.
        self.module.on = self._on  # type: ignore[method-assign]
        self.module.every = self._every  # type: ignore[method-assign]
        self.steps_run = 0

    @property
    def output_topics(self) -> set[str]:
        """Keys the module declared as outputs (after remaps)."""
        return {p.key for p in self.module._outputs}

    def _on(self, key: str, handler: Callable[[Any], Any], maxlen: int | None = None) -> None:
        self.bus.subscriber(self.module.key(key), handler, registry.lookup(key).model)

    def _every(self, period_s: float, fn: Callable[[], Any]) -> None:
        if period_s <= 0:
            raise ValueError(f"{self.module.name}: period must be > 0 s, not {period_s}")
        self.bus.steps.append(_Step(int(round(period_s * 1e9)), fn))

    async def _call(self, fn: Callable[..., Any], *args: Any) -> None:
        await self.module._call(fn, *args)  # the runtime's policy: count and log, never raise

    async def _steps_until(self, t: int, inclusive: bool) -> None:
        while self.bus.steps:
            step = min(self.bus.steps, key=lambda s: s.due)  # first declared wins a tie
            if step.due > t or (step.due == t and not inclusive):
                return
            self.clock.set(step.due)
            await self._call(step.fn)
            self.steps_run += 1
            step.due += step.period_ns

    async def run(self) -> ReplayResult:
        readers = [LogReader(f) for f in self.files]
        try:
            timed = [r for r in readers if r.contents.chunks] or readers  # an empty file has no times
            t0 = min(r.start_time for r in timed)
            t_end = max(r.end_time for r in timed)
            self.clock.set(t0)
            await self.module.setup()
            for s in self.bus.steps:
                s.due = t0
            own = self.output_topics
            n = 0

            def stop_at() -> int | None:
                """Inputs are whole only before the earliest damage: the replay ends there, so
                its outputs never run on a partial input (a reader learns of a damaged chunk
                before it yields anything at or after that chunk's time)."""
                times = [r.damage_time for r in readers if r.damage_time is not None]
                return min(times) if times else None

            stop = stop_at()
            for rec in merged(readers, keep=lambda k: k not in own and self.bus.wants(k)):
                stop = stop_at()
                if stop is not None and rec.log_time >= stop:
                    break
                await self._steps_until(rec.log_time, inclusive=False)
                self.clock.set(rec.log_time)
                await self._deliver(rec.topic, rec.data)
                n += 1
            stop = stop_at()
            if stop is None:
                await self._steps_until(t_end, inclusive=True)
            else:
                await self._steps_until(stop, inclusive=False)
            await self.module.teardown()
            return ReplayResult(self.bus.outputs, n, self.steps_run, self.module.errors,
                                self.bus.malformed,
                                [f"{r.path}: {r.damage}" for r in readers if r.damage], stop)
        finally:
            for r in readers:
                r.close()

    async def _deliver(self, topic: str, data: bytes) -> None:
        decoded: dict[type[Message], Message | None] = {}

        def as_model(model: type[Message]) -> Message | None:
            if model not in decoded:
                try:
                    decoded[model] = codec.decode(model, data)
                except codec.DecodeError:
                    decoded[model] = None
                    self.bus.malformed += 1
            return decoded[model]

        for r in self.bus.readers:
            if glob_match(r.key, topic) and (msg := as_model(r.model)) is not None:
                r.deliver(msg)
        for h in self.bus.handlers:
            if glob_match(h.key, topic) and (msg := as_model(h.model)) is not None:
                await self._call(h.fn, msg)


def write_outputs(outputs: list[Output], path: str, meta: dict[str, str]) -> None:
    """The outputs as MCAP; no wall-clock time goes in, so equal runs give equal bytes."""
    w = McapLogWriter(path, compression="zstd")
    w.add_metadata("dexter", meta)
    for o in outputs:
        ch = w.channel(o.topic, o.schema, schema_data=schema_json(o.schema))
        w.write(ch, o.log_time, o.stamp, o.data)
    w.close()


def replay_metadata(entry: str, files: list[str], params: dict[str, Any]) -> dict[str, str]:
    return {"replay_of": entry, "inputs": ",".join(Path(f).name for f in files),
            "params": json.dumps(params, sort_keys=True)}


def run_replay(module_cls: type[Module], files: list[str], **kw: Any) -> ReplayResult:
    return asyncio.run(Replay(module_cls, files, **kw).run())
