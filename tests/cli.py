"""`dexlaunch` as a real process, and the check of a refused command, for the CLI tests."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tests.conftest import REPO


def dexlaunch(*args: str | Path, timeout: float = 60, **kw) -> subprocess.CompletedProcess[str]:
    kw.setdefault("cwd", REPO)
    return subprocess.run([sys.executable, "-m", "dexlaunch", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, **kw)


def assert_refused(r: subprocess.CompletedProcess[str], *needles: str, code: int = 2) -> None:
    """Exit `code`, every needle in stderr, and no traceback."""
    assert r.returncode == code, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    for n in needles:
        assert n in r.stderr, (n, r.stderr)


def echo_process(ep: str, topic: str, count: int, timeout_s: float = 20) -> subprocess.Popen[str]:
    """`dexlaunch echo TOPIC --json --count N` on `ep`, running; the caller communicates."""
    return subprocess.Popen(
        [sys.executable, "-m", "dexlaunch", "echo", topic, "--connect", ep, "--json",
         "--count", str(count), "--timeout", f"{timeout_s:g}"],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(proc: subprocess.Popen[str], timeout: float = 30) -> tuple[str, str]:
    """(stdout, stderr) of a process once it ends; killed if it outlives `timeout`."""
    try:
        return proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
