"""Table rows from module statuses (for `ps`) and from a launcher's slots (for `up`)."""

from __future__ import annotations

import time

from dexlaunch.status_table import Row
from topics import registry
from topics.messages import ModuleStatus


def expected_rate(key: str) -> float:
    try:
        return registry.lookup(key).rate_hz
    except registry.UnknownTopic:
        return 0.0


def status_row(st: ModuleStatus, state: str | None = None) -> Row:
    from_launcher = st.pid == 0
    return Row(
        computer=st.computer or "local", module=st.module, state=state or str(st.state),
        pid=st.pid, uptime_s=None if from_launcher else st.uptime, restarts=st.restarts,
        rates={k: (hz, expected_rate(k)) for k, hz in st.output_rates.items()},
        stale_inputs=list(st.stale_inputs), dropped=sum(st.dropped.values()),
        malformed=sum(st.malformed.values()), timeouts=sum(st.timeouts.values()),
        cpu_percent=None if from_launcher else st.cpu_percent, message=st.message)


def slot_row(slot: object) -> Row:
    from dexlaunch.supervisor.slot import Slot

    assert isinstance(slot, Slot)
    st = slot.status
    fresh = st is not None and slot.state == "running"
    row = status_row(st) if fresh and st is not None else Row(slot.spec.computer, slot.spec.name,
                                                             slot.state)
    row.state = slot.state if slot.state != "running" or st is None else str(st.state)
    row.pid = slot.pid
    row.restarts = slot.tracker.total
    if slot.state == "attached":
        row.message = f"attached by {slot.attached_by}"
    elif slot.state in ("failed", "exited", "backoff") or not row.message:
        row.message = slot.message if slot.state != "running" else row.message
    if slot.pid and slot.started:
        row.uptime_s = time.monotonic() - slot.started
    return row
