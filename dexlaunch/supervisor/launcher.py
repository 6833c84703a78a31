"""The launcher of one computer: a router-mode Zenoh session that outlives its modules.

Thesis 5.1 (DEXLAUNCH) and DESIGN.md "Bus semantics": the launcher holds a router session on the
computer's known `listen` endpoints and dials the other computers' launchers; its modules are
peers that connect to it. It watches their statuses (heartbeats) and liveliness tokens, runs
one `Slot` per module, publishes the status of modules it gave up on (state=failed) so
`dexlaunch ps` shows them, yields a slot to `dexlaunch attach`, and shuts down in order:
SIGTERM to every module, a grace period, then SIGKILL.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import socket
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from dexlaunch.manifest.model import Computer, Manifest, ModuleSpec
from dexlaunch.supervisor.child import stop_adopted
from dexlaunch.supervisor.forked import Zygote, become_subreaper
from dexlaunch.supervisor.slot import Slot
from dexlaunch.trace import mark
from topics.bus import Bus, BusConfig
from topics.bus.subscriber import declare_decoding
from topics.messages import LaunchCommand, LaunchControl, ModuleState, ModuleStatus
from topics.runtime import ALIVE_PREFIX, alive_key

LAUNCHER_PREFIX = "dex/launcher"
ATTACH_PREFIX = "dex/attach"
WATCHDOG_TICK_S = 0.2
STALL_S = 1.0  # a watchdog tick this late means the launcher, not its modules, stood still
PUBLISH_PERIOD_S = 1.0


def launcher_key(computer: str) -> str:
    return f"{LAUNCHER_PREFIX}/{computer}"


def attach_key(computer: str, module: str, holder: str = "") -> str:
    """The liveliness token of an attach: one per holder, so two attaches can tell each other
    apart (`holder` is a single key chunk); without `holder`, the module's prefix."""
    base = f"{ATTACH_PREFIX}/{computer}/{module}"
    return f"{base}/{holder}" if holder else base


def local_endpoint(ep: str) -> str:
    """Where a module on this host dials a listen endpoint (0.0.0.0 is not dialable)."""
    return ep.replace("/0.0.0.0:", "/127.0.0.1:").replace("/[::]:", "/[::1]:")


@dataclass
class Placement:
    """What one `dexlaunch up` runs: the computers it stands for and their modules."""

    manifest: Manifest
    computers: list[Computer]
    modules: list[ModuleSpec]
    listen: list[str] = field(default_factory=list)
    connect: list[str] = field(default_factory=list)


class Launcher:
    def __init__(self, place: Placement, *, log_dir: Path, emit: Callable[[Slot | None, str], None],
                 echo: Callable[[Slot, str], None] | None = None,
                 display: Callable[[dict[str, Slot]], Awaitable[None]] | None = None,
                 zygote: Zygote | None = None) -> None:
        self.place = place
        self.emit = emit
        self.log_dir = log_dir
        self.slots: dict[str, Slot] = {}
        self.alive: set[str] = set()
        self._logs: list[IO[str]] = []
        self._stop = asyncio.Event()
        self._echo = echo
        self._display = display
        self.zygote = zygote
        self.bus: Bus | None = None
        self._decls: list[Any] = []  # raw Zenoh subscribers, undeclared before the bus closes

    # ---- set-up ------------------------------------------------------------------------------
    def _router_config(self) -> BusConfig:
        man = self.place.manifest
        shm = all(c.shm for c in self.place.computers)
        return BusConfig(mode="router", listen=self.place.listen, connect=self.place.connect,
                         multicast=man.multicast, shm=shm)

    def _module_bus(self, spec: ModuleSpec) -> BusConfig:
        comp = self.place.manifest.computer(spec.computer)
        return BusConfig(mode="peer", listen=["tcp/127.0.0.1:0"],
                         connect=[local_endpoint(ep) for ep in self.place.listen],
                         multicast=self.place.manifest.multicast, shm=comp.shm)

    def _make_slots(self) -> None:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        for spec in self.place.modules:
            log = open(self.log_dir / f"{spec.name}.log", "a")  # noqa: SIM115 - closed in run()
            self._logs.append(log)
            self.slots[spec.name] = Slot(spec, self._module_bus(spec), log, self.emit,
                                         self._echo, self.zygote, self.place.manifest.grace_s,
                                         on_done=lambda _slot: self._stop.set())

    def _declare(self, bus: Bus, loop: asyncio.AbstractEventLoop) -> None:
        def on_status(_key: str, st: ModuleStatus) -> None:
            loop.call_soon_threadsafe(self._on_status, st)

        def on_control(_key: str, msg: LaunchControl) -> None:
            loop.call_soon_threadsafe(self._on_control, msg)

        def on_alive(sample: Any) -> None:
            loop.call_soon_threadsafe(self._on_alive, str(sample.key_expr), str(sample.kind))

        live = bus.session.liveliness()
        self._decls += [
            declare_decoding(bus.session, "dex/status/*", ModuleStatus, on_status),
            declare_decoding(bus.session, "dex/control/launch", LaunchControl, on_control),
            live.declare_subscriber(f"{ALIVE_PREFIX}/**", on_alive, history=True),
            live.declare_subscriber(f"{ATTACH_PREFIX}/**", on_alive, history=True),
        ]
        for comp in self.place.computers:
            bus.token(launcher_key(comp.name))

    # ---- events from the bus (on the loop) ----------------------------------------------------
    def _on_status(self, st: ModuleStatus) -> None:
        slot = self.slots.get(st.module)
        if slot is not None and st.computer == slot.spec.computer:
            slot.on_status(st)

    def _on_control(self, msg: LaunchControl) -> None:
        slot = self.slots.get(msg.module)
        if slot is None:
            return
        if msg.command == LaunchCommand.ATTACH:
            slot.attach(msg.holder or "attach")
        else:
            slot.release(f"RELEASE from {msg.holder or 'attach'}")

    def _on_alive(self, key: str, kind: str) -> None:
        if "DELETE" in kind:
            self.alive.discard(key)
        else:
            self.alive.add(key)
        if key.startswith(ATTACH_PREFIX + "/"):
            computer, _sep, rest = key[len(ATTACH_PREFIX) + 1:].partition("/")
            module = rest.partition("/")[0]
            slot = self.slots.get(module)
            if slot is not None and computer == slot.spec.computer:
                if "DELETE" not in kind:
                    slot.attach(f"token {key}")
                elif not any(k.startswith(attach_key(computer, module) + "/")
                             for k in self.alive):  # the last holder's token went
                    slot.release("the attach token is gone")
        elif slot := self._slot_of_alive(key):
            if "DELETE" in kind:
                slot.wake.set()  # a token went: a slot waiting to take over may start
            else:
                slot.on_token()

    def _slot_of_alive(self, key: str) -> Slot | None:
        for slot in self.slots.values():
            if alive_key(slot.spec.computer, slot.spec.name) == key:
                return slot
        return None

    # ---- periodic work -----------------------------------------------------------------------
    async def _watchdog(self) -> None:
        last = time.monotonic()
        while True:
            now = time.monotonic()
            gap = now - last - WATCHDOG_TICK_S
            if gap > STALL_S:
                # The launcher itself did not run (SIGSTOP, swap): what the modules sent
                # meanwhile was not looked at, so blaming them would kill healthy modules.
                self.emit(None, f"the launcher was stalled for {gap:.1f} s; module watchdogs "
                          "start again with each module's next heartbeat")
                for slot in self.slots.values():
                    slot.resume_after_stall(gap, now)
            last = now
            for slot in self.slots.values():
                slot.check_watchdog(now)
            await asyncio.sleep(WATCHDOG_TICK_S)

    async def _publish_states(self, bus: Bus) -> None:
        """Statuses of modules with no live process of ours, so `ps` shows failed ones."""
        pubs: dict[str, Any] = {}
        host = socket.gethostname()
        while True:
            for name, slot in self.slots.items():
                state = {"failed": ModuleState.FAILED, "exited": ModuleState.STOPPED,
                         "backoff": ModuleState.STARTING}.get(slot.state)
                if state is None:
                    continue
                if name not in pubs:
                    pubs[name] = bus.publisher(f"dex/status/{name}", ModuleStatus)
                pubs[name].put(ModuleStatus(
                    stamp=time.time_ns(), source=f"launcher@{host}", module=name,
                    computer=slot.spec.computer, pid=0, state=state,
                    restarts=slot.tracker.total, message=slot.message))
            await asyncio.sleep(PUBLISH_PERIOD_S)

    # ---- running -----------------------------------------------------------------------------
    def request_stop(self) -> None:
        """Ctrl-C, SIGTERM or SIGHUP: stop in order; a second one kills every module at once
        (and each one killed so counts as failed, as after a grace period ran out)."""
        if self._stop.is_set():
            for slot in self.slots.values():
                if slot.pid:
                    self.emit(slot, "killed at once (a second stop request): SIGKILL")
                    slot.ever_failed = True
                slot.kill()
        self._stop.set()

    async def run(self, duration: float | None = None) -> int:
        """Run until stopped (signal, duration); 1 if any module failed, else 0."""
        loop = asyncio.get_running_loop()
        # SIGHUP: the terminal closed or the ssh link dropped; before, it killed the launcher
        # outright and left its modules' children behind.
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            loop.add_signal_handler(sig, self.request_stop)
        with contextlib.suppress(OSError):  # (the zygote made it one already)
            become_subreaper()  # modules' orphans come to us: shutdown stops them too
        if self.zygote is not None:
            entries = {m.entry.partition(":")[0] for m in self.place.modules}
            self.zygote.attach(loop, sorted(entries))
        try:
            self.bus = Bus(self._router_config())
        except Exception as exc:  # noqa: BLE001 - zenoh.ZError: say it plainly, start nothing
            reason = str(exc).split(" at /")[0]
            self.emit(None, f"error: cannot open the router on {', '.join(self.place.listen)}: "
                      f"{reason} (is another launcher of this computer running?)")
            return 1
        mark("launcher: router open")
        self._make_slots()
        self._declare(self.bus, loop)
        self.emit(None, f"router on {', '.join(self.place.listen)}"
                  + (f", dialing {', '.join(self.place.connect)}" if self.place.connect else "")
                  + (f" (other terminals: DEX_CONNECT={local_endpoint(self.place.listen[0])} dexlaunch ps)"
                     if self.place.listen else ""))
        tasks = [asyncio.ensure_future(s.run(self._gone_fn(s))) for s in self.slots.values()]
        helpers = [asyncio.ensure_future(self._watchdog()),
                   asyncio.ensure_future(self._publish_states(self.bus))]
        if self._display is not None:
            helpers.append(asyncio.ensure_future(self._display(self.slots)))
        try:
            async with asyncio.timeout(duration):
                await self._stop.wait()
        except TimeoutError:
            self.emit(None, f"duration {duration:g} s reached")
        await self.shutdown(tasks)
        for h in helpers:
            h.cancel()
        await asyncio.gather(*helpers, return_exceptions=True)
        for d in self._decls:
            d.undeclare()
        self.bus.close()
        if self.zygote is not None:
            self.zygote.close()
        for f in self._logs:
            f.close()
        failed = [s.spec.name for s in self.slots.values() if s.ever_failed]
        self.emit(None, "stopped; " + (f"failed: {', '.join(failed)}" if failed else "no failures"))
        return 1 if failed else 0

    def _gone_fn(self, slot: Slot) -> Callable[[], bool]:
        key = alive_key(slot.spec.computer, slot.spec.name)
        return lambda: key not in self.alive

    async def shutdown(self, tasks: list[asyncio.Task[Any]]) -> None:
        grace = self.place.manifest.grace_s
        self.emit(None, f"stopping {len(self.slots)} modules (SIGTERM, {grace:g} s grace, SIGKILL)")
        for slot in reversed(list(self.slots.values())):
            slot.stopping = True
            slot.terminate()
            slot.wake.set()
        await asyncio.gather(*(s.stop_process(grace) for s in self.slots.values()))
        await asyncio.wait(tasks, timeout=grace + 2.0)
        for t in tasks:
            t.cancel()
        zygote = {self.zygote.pid} if self.zygote is not None and self.zygote.pid else set()
        if left := await stop_adopted(grace, exclude=zygote):
            self.emit(None, f"stopped {len(left)} leftover process(es) of the modules "
                      f"(pid {', '.join(map(str, left))})")


def this_host() -> set[str]:
    names = {socket.gethostname(), socket.getfqdn(), os.uname().nodename}
    return {n for n in names if n} | {n.split(".")[0] for n in names if n}
