"""Starting one module as its own OS process, and ending it, with no orphans ever.

Each module runs `python -m topics.runtime ENTRY ...` (never a shell string) in a new session
(its own process group, so a terminal's Ctrl-C reaches only the launcher, which then stops the
modules in order), with PR_SET_PDEATHSIG=SIGKILL so it dies even when the launcher is SIGKILLed.
"""

from __future__ import annotations

import asyncio
import ctypes
import json
import os
import signal
import sys
from collections.abc import Callable

from dexlaunch.manifest.model import ModuleSpec
from topics.bus import ENV_BUS, BusConfig

PR_SET_PDEATHSIG = 1
_libc = ctypes.CDLL(None, use_errno=True) if sys.platform.startswith("linux") else None


def death_signal_preexec(parent: int) -> Callable[[], None]:
    """Runs in the child between fork and exec: die with the launcher (Linux only)."""

    def preexec() -> None:
        if _libc is not None:
            _libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:  # the launcher died before prctl took effect
            os._exit(1)

    return preexec


def module_argv(spec: ModuleSpec, restarts: int, params: dict[str, object] | None = None,
                python: list[str] | None = None) -> list[str]:
    argv = [*(python or [sys.executable]), "-m", "topics.runtime", spec.entry,
            "--name", spec.name, "--computer", spec.computer,
            "--params", json.dumps(spec.params if params is None else params),
            "--restarts", str(restarts)]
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
    return env


async def spawn(spec: ModuleSpec, bus: BusConfig, restarts: int) -> asyncio.subprocess.Process:
    return await asyncio.create_subprocess_exec(
        *module_argv(spec, restarts), env=module_env(spec, bus), stdin=asyncio.subprocess.DEVNULL,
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


def describe_exit(code: int) -> str:
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exited with code {code}"
