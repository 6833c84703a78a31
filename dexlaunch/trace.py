"""Start-up timeline marks, for `bench/launch_timeline.py` (stdlib only, nearly free when off).

With `$DEX_LAUNCH_TRACE` naming a file, every process of one `dexlaunch up` (the launcher, the
zygote and the modules, which inherit the variable) appends one line per mark:
`<CLOCK_MONOTONIC ns> <pid> <process CPU ns> <label>`. CLOCK_MONOTONIC is one clock for every
process of the machine, so the lines of all processes sort into one timeline. A short write
to a file opened with O_APPEND lands whole, so the processes need no lock.
"""

from __future__ import annotations

import os
import time

ENV_TRACE = "DEX_LAUNCH_TRACE"


def tracing() -> bool:
    return bool(os.environ.get(ENV_TRACE))


def cpu_ms(pid: int) -> float:
    """CPU time of every thread of process `pid` so far, in ms (from /proc; 0 if it is gone)."""
    total = 0
    try:
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/schedstat") as f:
                total += int(f.read().split()[0])
    except OSError:
        pass
    return total / 1e6


def mark(label: str) -> None:
    path = os.environ.get(ENV_TRACE)
    if not path:
        return
    line = f"{time.monotonic_ns()} {os.getpid()} {time.process_time_ns()} {label}\n"
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line.encode())
    finally:
        os.close(fd)
