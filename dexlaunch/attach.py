"""Taking over a module's slot in a live session (`dexlaunch attach`, thesis 5.1).

The attach process holds the token `dex/attach/<computer>/<module>` for as long as it lives and
says ATTACH on `dex/control/launch`; the owning launcher then stops its copy and does not
restart it. Only once the owner's copy's liveliness token is gone does the attached copy start
(two copies of a module never publish at once). When the attach process ends, or dies, its
token goes and it says RELEASE; the launcher waits for the attached copy's token to go, then
starts its own again.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
from dataclasses import dataclass

import yaml

from dexlaunch.manifest.model import ModuleSpec
from dexlaunch.supervisor.child import death_signal_preexec, module_argv, module_env
from dexlaunch.supervisor.launcher import attach_key
from topics.bus import Bus, BusConfig
from topics.messages import LaunchCommand, LaunchControl
from topics.runtime import alive_key
from topics.yamlcheck import construct, yaml_problem


class AttachError(RuntimeError):
    pass


#: After declaring its token, how long an attach waits before looking for others: longer than
#: the 0.5 s check, so a concurrent attach that passed it has declared its token too.
SETTLE_S = 0.6


def parse_overrides(items: list[str]) -> dict[str, object]:
    """`k=v` pairs; v is read as YAML (5, 0.5, true, [1, 2], text)."""
    out: dict[str, object] = {}
    for item in items:
        k, sep, v = item.partition("=")
        if not sep or not k:
            raise AttachError(f"--param {item!r}: expected KEY=VALUE")
        try:
            node = yaml.compose(v, Loader=yaml.SafeLoader) if v else None
            out[k] = construct(node) if v else ""
            bad = yaml_problem(node)
        except yaml.YAMLError as exc:
            raise AttachError(f"--param {item!r}: value is not YAML: {exc}") from None
        if bad:  # a duplicate key, an alias that recurses or expands too far
            raise AttachError(f"--param {item!r}: {bad.message}")
    return out


@dataclass
class Attach:
    spec: ModuleSpec
    params: dict[str, object]
    connect: list[str]
    shm: bool = True
    handover_s: float = 15.0
    holder: str = ""  # who holds the slot, as the launcher shows it (default host:pid)

    def _alive(self, bus: Bus) -> bool:
        key = alive_key(self.spec.computer, self.spec.name)
        return any(r.ok is not None for r in bus.session.liveliness().get(key, timeout=0.5))

    def take_slot(self, bus: Bus) -> None:
        """Hold the attach token and wait until the owner's copy is gone."""
        holder = self.holder or f"{socket.gethostname()}:{os.getpid()}"
        own = attach_key(self.spec.computer, self.spec.name, holder.replace("/", "_"))
        # A second attach used to wait for the first one's copy to go and then start, while
        # the launcher, told RELEASE by the first, restarted its own: two copies published.
        if self._holders(bus):
            raise self._taken()
        token = bus.token(own)
        # Two attaches started together both pass that check (each asks for 0.5 s). Once the
        # tokens are out, and after long enough for a concurrent one to have declared its own,
        # every holder sees the same set and the smallest key keeps the slot.
        time.sleep(SETTLE_S)
        holders = self._holders(bus)
        if holders and holders[0] != own:
            token.undeclare()
            raise self._taken()
        pub = bus.publisher("dex/control/launch")
        deadline = time.monotonic() + self.handover_s
        while self._alive(bus):
            if time.monotonic() > deadline:
                raise AttachError(f"{self.spec.name} is still alive after {self.handover_s:g} s; "
                                  "is its launcher running?")
            pub.put(LaunchControl(stamp=time.time_ns(), source=holder,
                                  command=LaunchCommand.ATTACH, module=self.spec.name,
                                  holder=holder))
            time.sleep(0.1)
        self._pub, self._holder = pub, holder

    def _holders(self, bus: Bus) -> list[str]:
        """The keys of the attach tokens of this module, sorted."""
        pattern = attach_key(self.spec.computer, self.spec.name) + "/**"
        replies = bus.session.liveliness().get(pattern, timeout=0.5)
        return sorted(str(r.ok.key_expr) for r in replies if r.ok is not None)

    def _taken(self) -> AttachError:
        return AttachError(f"{self.spec.name} is attached already (another `dexlaunch attach` "
                           "holds it); stop that one first")

    def release(self) -> None:
        self._pub.put(LaunchControl(stamp=time.time_ns(), source=self._holder,
                                    command=LaunchCommand.RELEASE, module=self.spec.name,
                                    holder=self._holder))

    def run_foreground(self, python: list[str] | None) -> int:
        """The module in this terminal; Ctrl-C reaches it (same process group) and ends it."""
        bus_cfg = BusConfig(mode="peer", listen=["tcp/127.0.0.1:0"], connect=self.connect,
                            shm=self.shm)
        proc = subprocess.Popen(module_argv(self.spec, 0, self.params, python),
                                env=module_env(self.spec, bus_cfg),
                                preexec_fn=death_signal_preexec(os.getpid()))
        def forward(sig: int, _frame: object) -> None:
            # The module shuts itself down on SIGINT/SIGTERM; a terminal's Ctrl-C reaches it
            # directly too, and a second SIGINT is harmless.
            if proc.poll() is None:
                proc.send_signal(sig)

        old = {sig: signal.signal(sig, forward) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            return proc.wait()
        finally:
            for sig, handler in old.items():
                signal.signal(sig, handler)
            if proc.poll() is None:
                proc.kill()
                proc.wait()
