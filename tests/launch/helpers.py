"""Running `dexlaunch` as real processes in tests: manifests in tmp_path, launchers whose
output lines are read on a thread, and waits that are always bounded."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import psutil
import yaml

from tests.conftest import REPO, wait_until

PY = sys.executable
MARK_VAR = "DEX_TEST_MARK"


def write_manifest(path: Path, session: str, computers: list[dict[str, Any]],
                   modules: list[dict[str, Any]], **extra: Any) -> Path:
    path.write_text(yaml.safe_dump({"session": session, "computers": computers,
                                    "modules": modules, **extra}, sort_keys=False))
    return path


class LauncherProc:
    """`python -m dexlaunch up ... --plain`, optionally inside a network namespace."""

    STARTED = re.compile(r"(\S+)/(\S+): started pid (\d+)")

    def __init__(self, manifest: Path, *args: str, netns: str | None = None,
                 log_dir: Path | None = None) -> None:
        cmd = [PY, "-m", "dexlaunch", "up", str(manifest), "--plain", *args]
        if log_dir is not None:
            cmd += ["--log-dir", str(log_dir)]
        if netns:
            cmd = ["ip", "netns", "exec", netns, *cmd]
        #: Inherited by every process of this session (zygote, forked and exec'd modules).
        self.mark = f"{os.getpid()}-{time.monotonic_ns()}"
        env = {**os.environ, MARK_VAR: self.mark}
        self.proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, env=env,
                                     stderr=subprocess.STDOUT, text=True, bufsize=1)
        self.lines: list[tuple[float, str]] = []
        self._lock = threading.Lock()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            with self._lock:
                self.lines.append((time.monotonic(), line.rstrip()))

    def text(self) -> str:
        with self._lock:
            return "\n".join(line for _t, line in self.lines)

    def wait_line(self, pattern: str, timeout: float, after: float = 0.0) -> re.Match[str] | None:
        rx = re.compile(pattern)

        def find() -> re.Match[str] | None:
            with self._lock:
                for t, line in self.lines:
                    if t >= after and (m := rx.search(line)):
                        return m
            return None

        return wait_until(find, timeout)

    def started(self) -> dict[str, list[int]]:
        """Every pid the launcher started, per module."""
        out: dict[str, list[int]] = {}
        with self._lock:
            for _t, line in self.lines:
                if m := self.STARTED.search(line):
                    out.setdefault(m.group(2), []).append(int(m.group(3)))
        return out

    def stop(self, sig: int = signal.SIGINT, timeout: float = 15.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=5)
            raise AssertionError(f"launcher did not stop within {timeout} s:\n{self.text()}") from None

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=5)
        for pids in self.started().values():
            for pid in pids:
                try:
                    os.kill(pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass


def running(pid: int) -> bool:
    """True while `pid` is a live, non-zombie process."""
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def session_processes(mark: str) -> list[int]:
    """Pids of live processes of one launcher's session (they inherit its $DEX_TEST_MARK)."""
    out = []
    for p in psutil.process_iter(["pid"]):
        try:
            if p.environ().get(MARK_VAR) == mark and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p.pid)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return out
