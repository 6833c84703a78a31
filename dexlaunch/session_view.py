"""What `dexlaunch ps` sees of a live session, from any machine: liveliness tokens and statuses.

It needs no launcher of its own: a client session dials one launcher's router (the routers of
the session link every computer), asks for the `dex/alive/**` and `dex/launcher/**` tokens and
listens to `dex/status/*` for a little over one status period.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from dexlaunch.client import open_client
from dexlaunch.rows import status_row
from dexlaunch.status_table import Row
from topics.bus import Bus
from topics.bus.subscriber import declare_decoding
from topics.messages import ModuleState, ModuleStatus
from topics.runtime import ALIVE_PREFIX

LAUNCHER_PREFIX = "dex/launcher"
LAUNCHER_STATES = {ModuleState.FAILED: "failed", ModuleState.STOPPED: "exited",
                   ModuleState.STARTING: "backoff"}


@dataclass
class SessionView:
    rows: list[Row] = field(default_factory=list)
    launchers: list[str] = field(default_factory=list)  # computers with a live launcher


def _tokens(bus: Bus, prefix: str, timeout: float) -> list[tuple[str, str]]:
    """(computer, name) of each live token `prefix/computer[/name]`."""
    out = []
    for reply in bus.session.liveliness().get(f"{prefix}/**", timeout=timeout):
        if reply.ok is None:
            continue
        parts = str(reply.ok.key_expr)[len(prefix) + 1:].split("/")
        out.append((parts[0], parts[1] if len(parts) > 1 else ""))
    return out


def merge(alive: list[tuple[str, str]], statuses: dict[tuple[str, str], ModuleStatus],
          launcher_says: dict[tuple[str, str], ModuleStatus]) -> list[Row]:
    """Rows for every module: alive ones from their own status, others as their launcher says."""
    rows = []
    for key in sorted(set(alive) | set(launcher_says) | set(statuses)):
        own = statuses.get(key)
        if key in alive:
            rows.append(status_row(own) if own else Row(key[0], key[1], "starting"))
        elif key in launcher_says:
            st = launcher_says[key]
            rows.append(status_row(st, LAUNCHER_STATES.get(st.state, str(st.state))))
        elif own is not None:
            rows.append(status_row(own, "gone"))
    return rows


def collect(connect: list[str], wait_s: float = 1.3) -> SessionView:
    bus = open_client(connect)
    statuses: dict[tuple[str, str], ModuleStatus] = {}
    launcher_says: dict[tuple[str, str], ModuleStatus] = {}

    def on_status(_key: str, st: ModuleStatus) -> None:
        key = (st.computer or "local", st.module)
        (launcher_says if st.pid == 0 else statuses)[key] = st
        if st.pid != 0:
            launcher_says.pop(key, None)  # the module is back: its own status wins

    sub = declare_decoding(bus.session, "dex/status/*", ModuleStatus, on_status)
    try:
        time.sleep(wait_s)
        alive = _tokens(bus, ALIVE_PREFIX, 1.0)
        launchers = sorted(c for c, _ in _tokens(bus, LAUNCHER_PREFIX, 1.0))
        return SessionView(merge(alive, dict(statuses), dict(launcher_says)), launchers)
    finally:
        sub.undeclare()
        bus.close()
