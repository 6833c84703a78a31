"""Record from two processes, play back, receive the same payloads in order and in time."""

from __future__ import annotations

import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np

from logs.payload import from_sample
from logs.reader import LogReader
from tests.conftest import wait_until
from tests.logs.conftest import DEX, Statuses

TOPICS = ("dex/detect/peer/lines", "dex/camera/test/frame")


def publish_then_stop(statuses: Statuses, rec, pubs: list) -> tuple[int, str, str]:
    """Once the recorder reports, let each publisher send its burst, then Ctrl-C the recorder:
    its (exit code, stdout, stderr)."""
    for p in pubs:
        p.expect("ready")
    assert wait_until(lambda: len(statuses) >= 1, 20), "the recorder never reported"
    time.sleep(0.5)  # let the publishers find the recorder's subscription
    for p in pubs:
        p.send("go")
    for p in pubs:
        p.expect("done")
    time.sleep(0.3)
    rec.proc.send_signal(signal.SIGINT)
    return rec.finish(30)


def test_record_two_processes_then_play_back(hub, publishers, procs, tmp_path: Path) -> None:
    bus, ep = hub
    statuses = Statuses(bus, "record-")
    out = tmp_path / "run.mcap"
    rec = procs([*DEX, "record", "-o", str(out), "--connect", ep, "--chunk-size", "1"])
    lines = publishers("lines", ep, 150, 100.0)
    frames = publishers("frames", ep, 20, 15.0)
    code, stdout, stderr = publish_then_stop(statuses, rec, [lines, frames])
    assert code == 0, stderr
    assert "0 dropped" in stdout
    live = [ln for ln in stdout.splitlines() if "msg/s" in ln]  # one line a second, not a TTY
    assert live and "MB/s" in live[-1] and "dropped" in live[-1]

    with LogReader(str(out)) as r:
        assert r.damage is None
        recorded = [(m.topic, m.log_time, m.data) for m in r.messages(keep=TOPICS.__contains__)]
    assert sum(t == TOPICS[0] for t, _, _ in recorded) == 150
    assert sum(t == TOPICS[1] for t, _, _ in recorded) == 20

    # When each sample reached this process: the hub is a router, and a Zenoh router stamps
    # every sample it receives (HLC, NTP64), before any Python runs. zenoh-python runs each
    # subscriber's callbacks on a thread of its own, so across the two topics the order in
    # which callbacks append is not the order of arrival: on a loaded machine a frame's
    # callback, which copies 900 KB, appended after that of a line that arrived 20-70 ms later.
    got: list[tuple[float, str, bytes]] = []
    lock = threading.Lock()

    def on(sample) -> None:
        ts = sample.timestamp
        arrived = float("nan") if ts is None else ts.get_time_as_ntp64().as_nanos() / 1e9
        att = sample.attachment
        data, _schema, _stamp = from_sample(sample.payload.to_bytes(),
                                            None if att is None else att.to_bytes())
        with lock:
            got.append((arrived, str(sample.key_expr), data))

    subs = [bus.session.declare_subscriber(t, on) for t in TOPICS]
    play = procs([*DEX, "play", str(out), "--connect", ep, "--topics", *TOPICS, "--delay", "1"])
    code, stdout, stderr = play.finish(60)
    for s in subs:
        s.undeclare()
    assert code == 0, stderr
    assert "Traceback" not in stderr
    assert wait_until(lambda: len(got) >= len(recorded), 5)
    assert all(np.isfinite(w) for w, _, _ in got), "the hub (a router) did not timestamp a sample"
    got.sort(key=lambda g: g[0])
    # Every payload, byte for byte, in the recorded order, across topics too.
    assert [(t, d) for _, t, d in got] == [(t, d) for t, _, d in recorded]
    arrival = np.array([w for w, _, _ in got])
    played = np.diff(arrival)
    original = np.diff([t for _, t, _ in recorded]) / 1e9
    err = np.abs(played - original)
    p95 = float(np.percentile(err, 95))
    print(f"inter-message timing error p95 {p95 * 1e3:.2f} ms, max {err.max() * 1e3:.2f} ms",
          file=sys.stderr)
    assert p95 < 0.005


def test_record_finds_the_session_through_dex_connect(hub, publishers, procs, tmp_path: Path) -> None:
    """Like topics, echo and ps, `dexlaunch record` without --connect (and outside a session,
    no $DEX_BUS) joins $DEX_CONNECT; it used to join nothing and record only its own status."""
    import os

    bus, ep = hub
    statuses = Statuses(bus, "record-")
    out = tmp_path / "env.mcap"
    env = {k: v for k, v in os.environ.items() if k != "DEX_BUS"} | {"DEX_CONNECT": ep}
    rec = procs([*DEX, "record", "-o", str(out)], env=env)
    code, _stdout, stderr = publish_then_stop(statuses, rec, [publishers("lines", ep, 30, 100.0)])
    assert code == 0, stderr
    with LogReader(str(out)) as r:
        got = sum(m.topic == TOPICS[0] for m in r.messages())
    assert got == 30
