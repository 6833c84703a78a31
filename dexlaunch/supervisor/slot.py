"""One module's slot on a launcher: start, watch, restart by policy, yield to `attach`.

Thesis 5.1 (DEXLAUNCH launches the correct software on each computer). The slot owns at most one
process at a time. It watches the process's exit and its heartbeat (the module's 1 Hz status,
which comes from its event loop, so a hung loop stops it): no heartbeat for `watchdog_s`
(or none at all within `startup_s`) and the process is SIGKILLed and handled like a crash.
"""

from __future__ import annotations

import asyncio
import signal
import time
from collections.abc import Callable
from typing import IO

from dexlaunch.manifest.model import ModuleSpec
from dexlaunch.supervisor.child import describe_exit, kill_leftovers, signal_group, spawn
from dexlaunch.supervisor.forked import ForkedProcess, Zygote
from dexlaunch.supervisor.policy import RestartTracker
from dexlaunch.trace import cpu_ms, mark, tracing
from topics.bus import BusConfig
from topics.messages import ModuleState, ModuleStatus

Emit = Callable[["Slot", str], None]
HANDBACK_S = 10.0  # longest wait for an attached copy's token to go before starting ours
CHUNK = 64 * 1024  # bytes read from a module's output at a time
MAX_LINE = 64 * 1024  # a longer line is logged in pieces of this many bytes


class Slot:
    def __init__(self, spec: ModuleSpec, bus: BusConfig, log: IO[str] | None, emit: Emit,
                 echo: Callable[[Slot, str], None] | None, zygote: Zygote | None = None,
                 grace_s: float = 5.0, on_done: Callable[[Slot], None] | None = None) -> None:
        self.spec = spec
        self.bus = bus
        self.log = log
        self.emit = emit
        self.echo = echo
        self.zygote = zygote
        self.grace_s = grace_s
        self.on_done = on_done  # a module with ends_session finished cleanly
        self.tracker = RestartTracker(spec.restart)
        self.state = "pending"  # starting running backoff attached exited failed stopped
        self.proc: asyncio.subprocess.Process | ForkedProcess | None = None
        self.started = 0.0
        self.last_beat: float | None = None
        self.beat = -1
        self.status: ModuleStatus | None = None
        self.message = ""
        self.ever_failed = False
        self.attached_by = ""  # holder of the slot while `dexlaunch attach` runs it
        self.stopping = False
        self.wake = asyncio.Event()
        self._watchdog_fired = ""
        self._rejoining = False  # not heard from since the launcher's stall
        self._stopping_proc: asyncio.subprocess.Process | ForkedProcess | None = None

    # ---- called by the launcher --------------------------------------------------------------
    @property
    def pid(self) -> int:
        return self.proc.pid if self.proc and self.proc.returncode is None else 0

    def on_status(self, st: ModuleStatus) -> None:
        if self.proc is None or st.pid != self.proc.pid or st.heartbeat == self.beat:
            return
        if st.state in (ModuleState.STOPPING, ModuleState.STOPPED):
            return  # its last words (Module.run's finally), not a heartbeat: it may never have run
        self.beat = st.heartbeat
        self.last_beat = time.monotonic()
        self._rejoining = False
        self.status = st
        if self.state == "starting":
            self.state = "running"
            self.emit(self, f"running (pid {st.pid})")

    def on_token(self) -> None:
        """Our module's liveliness token appeared: it is live (its first status may be lost:
        it is published before the routes to the launcher are up)."""
        if self.state == "starting" and self.pid:
            self.state = "running"
            if tracing():  # the module's CPU (all its threads) until its token was seen
                mark(f"launcher: token {self.spec.name} cpu={cpu_ms(self.pid):.1f}")
            self.emit(self, f"running (pid {self.pid})")
        elif self.state == "running" and self.last_beat is not None:
            # The token came back: the module's link expired (it stood still for a lease:
            # SIGSTOP, swapping) and it has just connected again. Its heartbeats of that time
            # are lost and the first ones after the reconnect reach nobody yet, so its
            # watchdog window starts again now (a 2 s pause was killed by a 3 s watchdog).
            self.last_beat = max(self.last_beat, time.monotonic())

    def check_watchdog(self, now: float) -> None:
        if self.proc is None or self.proc.returncode is not None or self._watchdog_fired:
            return
        if self.last_beat is None:
            if now - self.started > self.spec.startup_s:
                after = " of the launcher's stall" if self._rejoining else ""
                self._fire(f"no heartbeat within startup_s={self.spec.startup_s:g} s{after}")
        elif self.spec.watchdog_s and now - self.last_beat > self.spec.watchdog_s:
            self._fire(f"watchdog: no heartbeat for {now - self.last_beat:.1f} s "
                       f"(watchdog_s={self.spec.watchdog_s:g})")

    def resume_after_stall(self, gap_s: float, now: float) -> None:
        """The launcher itself did not run for `gap_s` (SIGSTOP, a swap storm). Its router's
        links to the modules expired meanwhile (1 s lease: topics/bus/config.py), so each
        module must connect again, as at its start, and the heartbeats of that time are lost:
        the watchdog waits up to `startup_s` for the next one, then watches as usual. Counting
        `watchdog_s` from the resume instead killed healthy modules whose first beat after
        the reconnect came 1.5 s later (measured: 0.5 or 1.5 s)."""
        if self.last_beat is not None:
            self.last_beat = None
            self.started = now
            self._rejoining = True
        else:
            self.started += gap_s

    def _fire(self, why: str) -> None:
        self._watchdog_fired = why
        assert self.proc is not None
        signal_group(self.proc.pid, signal.SIGKILL)

    def attach(self, holder: str) -> None:
        """`dexlaunch attach` takes the slot (its message or its token, whichever comes first)."""
        if not self.attached_by:
            self.attached_by = holder
            self.emit(self, f"attach requested by {holder}: stopping own copy")
            self.wake.set()

    def release(self, why: str) -> None:
        """The attached copy is done (its RELEASE, or its token went); only one holds a slot."""
        if self.attached_by:
            self.attached_by = ""
            self.emit(self, f"released ({why})")
            self.wake.set()

    def terminate(self) -> None:
        if self.proc and self.proc.returncode is None:
            signal_group(self.proc.pid, signal.SIGTERM)

    def kill(self) -> None:
        if self.proc and self.proc.returncode is None:
            signal_group(self.proc.pid, signal.SIGKILL)

    # ---- the slot's own task -----------------------------------------------------------------
    async def run(self, slot_gone: Callable[[], bool]) -> None:
        """Until the launcher stops; `slot_gone()` says no token of this module is alive."""
        yielded = 0.0
        while not self.stopping:
            if self.attached_by:
                self.state = "attached"
                await self._wait_wake()
                yielded = time.monotonic()
                continue
            # After an attach, wait until that copy's token is gone: two never publish at once.
            while yielded and not slot_gone() and time.monotonic() - yielded < HANDBACK_S:
                await self._wait_wake(0.05)
            yielded = 0.0
            if self.stopping or self.attached_by:
                continue
            try:
                await self._start()
            except Exception as exc:  # noqa: BLE001 - fork/exec failed: a failed start, by policy
                self.proc = None
                code, why = 127, f"could not start: {exc}"
            else:
                code, why = await self._wait_exit()
            if self.stopping:
                break
            if self.attached_by and not self._watchdog_fired:
                continue  # we stopped it to yield the slot
            failed = bool(self._watchdog_fired) or code != 0
            if self.spec.ends_session and not failed:
                self.state = "exited"
                self.emit(self, "finished: ending the session")
                if self.on_done is not None:
                    self.on_done(self)
                while not self.stopping:
                    await self._wait_wake()
                break
            self.ever_failed |= failed
            decision = self.tracker.on_exit(time.monotonic(), failed, why)
            self.message = decision.reason
            self.emit(self, decision.reason)
            if not decision.restart:
                self.state = "failed" if decision.failed else "exited"
                while not self.stopping and not self.attached_by:
                    await self._wait_wake()
                continue
            self.state = "backoff"
            await self._backoff(decision.delay_s)
        self.state = "stopped"

    async def _start(self) -> None:
        self.state = "starting"
        self.last_beat = None
        self.beat = -1
        self._watchdog_fired = ""
        self._rejoining = False
        self.started = time.monotonic()
        mark(f"launcher: spawn {self.spec.name}")
        self.proc = await spawn(self.spec, self.bus, self.tracker.total, self.zygote)
        mark(f"launcher: pid {self.spec.name}")
        self.emit(self, f"started pid {self.proc.pid}")

    async def _wait_exit(self) -> tuple[int, str]:
        proc = self.proc
        assert proc is not None
        pump = asyncio.ensure_future(self._pump(proc))
        ended = asyncio.ensure_future(proc.wait())
        while not ended.done():
            waker = asyncio.ensure_future(self.wake.wait())
            await asyncio.wait({ended, waker}, return_when=asyncio.FIRST_COMPLETED)
            waker.cancel()
            self.wake.clear()
            if (self.attached_by or self.stopping) and not ended.done():
                # Stopping: the launcher's shutdown may have passed this slot while it was
                # still starting the process, so it stops its own.
                await self.stop_process(self.grace_s)
        code = ended.result()
        kill_leftovers(proc.pid)
        # A module's own children may hold its output open: read what is left, then stop.
        await asyncio.wait({pump}, timeout=1.0)
        pump.cancel()
        if isinstance(proc, ForkedProcess):
            proc.close_output()
        why = self._watchdog_fired or describe_exit(code)
        return code, why

    async def stop_process(self, grace_s: float) -> None:
        """SIGTERM, a grace period, then SIGKILL."""
        proc = self.proc
        if proc is None or proc.returncode is not None:
            return
        if self._stopping_proc is proc:  # the launcher and the slot's own task both ask
            await asyncio.shield(proc.wait())
            return
        self._stopping_proc = proc
        self.terminate()
        try:
            async with asyncio.timeout(grace_s):
                await asyncio.shield(proc.wait())
        except TimeoutError:
            self.emit(self, f"did not stop within {grace_s:g} s: SIGKILL")
            self.ever_failed = True
            self.kill()
            await proc.wait()

    async def _pump(self, proc: asyncio.subprocess.Process | ForkedProcess) -> None:
        """Every line the module prints, to its log file and the report. Read in chunks, not by
        readline: a line longer than the stream's limit raised ValueError there, which ended
        the pump, and the module then blocked on its full pipe. A longer line is cut into
        pieces of MAX_LINE bytes."""
        assert proc.stdout is not None
        rest = b""
        while chunk := await proc.stdout.read(CHUNK):
            rest += chunk
            *lines, rest = rest.split(b"\n")
            while len(rest) >= MAX_LINE:
                lines.append(rest[:MAX_LINE])
                rest = rest[MAX_LINE:]
            for raw in lines:
                self._line(raw)
        if rest:
            self._line(rest)

    def _line(self, raw: bytes) -> None:
        line = raw.decode(errors="replace").rstrip()
        if self.log is not None:
            self.log.write(line + "\n")
            self.log.flush()
        if self.echo is not None:
            self.echo(self, line)

    async def _backoff(self, delay_s: float) -> None:
        """The whole backoff, unless the launcher stops or an attach takes the slot. Other wakes
        (the dead copy's liveliness token going, which comes right after its exit) used to end
        it early, so every restart came within milliseconds, whatever the policy said."""
        deadline = time.monotonic() + delay_s
        while not self.stopping and not self.attached_by and (left := deadline - time.monotonic()) > 0:
            await self._wait_wake(left)

    async def _wait_wake(self, timeout: float | None = None) -> None:
        try:
            async with asyncio.timeout(timeout):
                await self.wake.wait()
        except TimeoutError:
            pass
        self.wake.clear()
