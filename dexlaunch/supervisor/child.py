"""Starting one module as its own OS process, and ending it, with no orphans ever.

Each module runs `python -m topics.runtime ENTRY ...` (never a shell string; or the same
arguments in a process forked by the zygote, see zygote.py) in a new session
(its own process group, so a terminal's Ctrl-C reaches only the launcher, which then stops the
modules in order), with PR_SET_PDEATHSIG=SIGKILL so it dies even when the launcher is SIGKILLed.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import signal
import sys

from dexlaunch.manifest.model import ModuleSpec
from dexlaunch.supervisor.forked import ForkedProcess, Zygote, death_signal_preexec
from topics.bus import ENV_BUS, BusConfig
from topics.bus.config import default_runtime


def module_argv(spec: ModuleSpec, restarts: int, params: dict[str, object] | None = None,
                python: list[str] | None = None) -> list[str]:
    argv = [*(python or [sys.executable]), "-m", "topics.runtime", spec.entry,
            "--name", spec.name, "--computer", spec.computer,
            "--params", json.dumps(spec.params if params is None else params),
            "--restarts", str(restarts)]
    if spec.nice:
        argv += ["--nice", str(spec.nice)]
    for k, v in spec.remap.items():
        argv += ["--remap", f"{k}={v}"]
    for k, t in spec.timeouts.items():
        argv += ["--timeout", f"{k}={t}"]
    return argv


def module_env(spec: ModuleSpec, bus: BusConfig) -> dict[str, str]:
    env = dict(os.environ)
    env.update(spec.env)
    env[ENV_BUS] = bus.to_json()
    env.setdefault("PYTHONUNBUFFERED", "1")
    # One tokio worker (topics/bus/config.py) unless the module's env or ours sets another.
    # Measured here: a module's Zenoh CPU until all 12 of bench/launch.py were live about
    # halved (18 to 9 ms), idle CPU about -40 %.
    default_runtime(env)
    return env


#: Variables read when an interpreter or a library starts: a fork from the zygote would ignore them.
STARTUP_ENV = ("PYTHON", "LD_", "OMP_", "OPENBLAS_", "MKL_", "OPENCV_", "MALLOC_")


def needs_exec(spec: ModuleSpec) -> bool:
    return any(k.startswith(STARTUP_ENV) for k in spec.env)


async def spawn(spec: ModuleSpec, bus: BusConfig, restarts: int,
                zygote: Zygote | None = None) -> asyncio.subprocess.Process | ForkedProcess:
    """The module's process: forked by the zygote when there is one, else a fresh interpreter."""
    argv, env = module_argv(spec, restarts), module_env(spec, bus)
    if zygote is not None and not needs_exec(spec) and await zygote.usable():
        try:
            return await zygote.spawn(argv[3:], env, os.getcwd())
        except (OSError, RuntimeError, TimeoutError):
            pass  # the zygote is gone or stuck: a fresh interpreter still works
    return await asyncio.create_subprocess_exec(
        *argv, env=env, stdin=asyncio.subprocess.DEVNULL,
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.STDOUT,
        start_new_session=True, preexec_fn=death_signal_preexec(os.getpid()))


def signal_group(pid: int, sig: int) -> None:
    """Signal the module's whole process group (its own children too); gone already is fine."""
    try:
        os.killpg(pid, sig)
    except (ProcessLookupError, PermissionError):
        try:
            os.kill(pid, sig)
        except (ProcessLookupError, PermissionError):
            pass


def kill_leftovers(pgid: int) -> None:
    """SIGKILL what is left of a module's process group once the module itself has exited
    (children it started and left behind; they would be orphans). Called right after the exit
    is reaped, so the group id cannot have been reused; never falls back to the pid."""
    try:
        os.killpg(pgid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def adopted(exclude: set[int]) -> dict[int, str]:
    """This process's children but `exclude`, pid -> state letter (from /proc): once the
    modules are reaped, these are what they left behind, which the launcher adopted as the
    child subreaper (a grandchild that made itself a session leader, a dead module's child)."""
    me, out = os.getpid(), {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) in exclude:
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()  # after "pid (comm)"
        except OSError:
            continue
        if int(fields[1]) == me:
            out[int(entry)] = fields[0]
    return out


async def stop_adopted(grace_s: float, exclude: set[int]) -> list[int]:
    """SIGTERM, at most `grace_s` (2 s at the most), SIGKILL, and reap every adopted process;
    the pids of those that were alive. Call it only once every module has been reaped: it
    waits for these pids by number."""
    found = adopted(exclude)
    alive = [p for p, state in found.items() if state != "Z"]
    for pid in alive:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGTERM)
    left = set(found)
    deadline = asyncio.get_running_loop().time() + min(grace_s, 2.0)
    while left:
        for pid in list(left):
            with contextlib.suppress(ChildProcessError):
                if os.waitpid(pid, os.WNOHANG)[0] == 0:
                    continue
            left.discard(pid)
        if not left:
            break
        if asyncio.get_running_loop().time() >= deadline:
            for pid in left:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            for pid in left:
                with contextlib.suppress(ChildProcessError):
                    os.waitpid(pid, 0)
            break
        await asyncio.sleep(0.05)
    return alive


def describe_exit(code: int) -> str:
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exited with code {code}"
