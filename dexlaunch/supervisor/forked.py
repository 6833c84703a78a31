"""The launcher's side of the zygote: ask for a module process, then wait for it like a child.

`ForkedProcess` offers what the slot uses of asyncio.subprocess.Process (pid, returncode,
wait(), stdout), built on a pidfd (Linux 5.3+), so the launcher reaps the module it adopted.
"""

from __future__ import annotations

import asyncio
import ctypes
import itertools
import json
import os
import select
import signal
import socket
import sys
import time
from typing import Any

from dexlaunch.supervisor.zygote import serve, threads

PR_SET_CHILD_SUBREAPER = 36
PR_SET_PDEATHSIG = 1


class ForkedProcess:
    def __init__(self, pid: int, out_fd: int, loop: asyncio.AbstractEventLoop) -> None:
        self.pid = pid
        self.returncode: int | None = None
        self._done: asyncio.Future[int] = loop.create_future()
        self._pidfd = os.pidfd_open(pid)
        loop.add_reader(self._pidfd, self._reap)
        self.stdout = asyncio.StreamReader(limit=1 << 20)
        self._out = os.fdopen(out_fd, "rb", buffering=0)
        self._transport: Any = None

    async def start_reading(self, loop: asyncio.AbstractEventLoop) -> None:
        proto = asyncio.StreamReaderProtocol(self.stdout)
        self._transport, _ = await loop.connect_read_pipe(lambda: proto, self._out)

    def _reap(self) -> None:
        loop = asyncio.get_running_loop()
        loop.remove_reader(self._pidfd)
        os.close(self._pidfd)
        try:
            _pid, status = os.waitpid(self.pid, 0)
            self.returncode = os.waitstatus_to_exitcode(status)
        except ChildProcessError:
            self.returncode = 255  # someone else reaped it; report a failure
        self._done.set_result(self.returncode)

    def close_output(self) -> None:
        """Stop reading the module's output (its own children may keep the pipe open)."""
        if self._transport is not None:
            self._transport.close()

    async def wait(self) -> int:
        return await asyncio.shield(self._done)


def death_signal_preexec(parent: int) -> Any:
    """Runs in a child between fork and exec: die with the launcher (Linux only)."""

    def preexec() -> None:
        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:  # the launcher died before prctl took effect
            os._exit(1)

    return preexec


def become_subreaper() -> None:
    """Orphans of this process's descendants become its children (PR_SET_CHILD_SUBREAPER)."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "PR_SET_CHILD_SUBREAPER failed")
    if not hasattr(os, "pidfd_open"):
        raise OSError("os.pidfd_open is not available")


class Zygote:
    """One zygote process per launcher; `spawn()` is safe to call concurrently.

    `fork()` makes the launcher itself the zygote's image: called once the launcher has
    imported the runtime and read the manifest, and before it has a thread or a Zenoh session,
    it costs one fork instead of a second interpreter importing it all again.
    """

    def __init__(self, sock: socket.socket, pid: int) -> None:
        self._sock: socket.socket | None = sock
        self.pid = pid
        self._ids = itertools.count(1)
        self._waiting: dict[int, asyncio.Future[int]] = {}
        self._ready: asyncio.Future[bool] | None = None
        self._preloaded: asyncio.Future[bool] | None = None
        self._dead = False
        self._seen_ready = False  # replies that came before attach() (to `check`)
        self._safe: bool | None = None  # single-threaded after importing the entries
        self.threads = 1  # the zygote's threads after the check (more: forking is unsafe)

    @classmethod
    def fork(cls) -> Zygote:
        """Fork this process as the zygote; OSError when it is not single-threaded."""
        become_subreaper()
        if (n := threads()) > 1:
            raise OSError(f"the launcher has {n} threads; forking it is not safe")
        parent = os.getpid()
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # the zygote: never return into the launcher's code
            code = 1
            try:
                ours.close()
                os.setsid()  # a terminal's Ctrl-C is for the launcher, which then closes us
                death_signal_preexec(parent)()
                devnull = os.open(os.devnull, os.O_RDONLY)
                os.dup2(devnull, 0)
                os.close(devnull)
                serve(theirs.fileno(), parent)
                code = 0
            except BaseException:  # noqa: BLE001 - say why, as an interpreter would
                import traceback

                traceback.print_exc()
            finally:
                os._exit(code)
        theirs.close()
        ours.setblocking(False)
        return cls(ours, pid)

    def send_check(self, modules: list[dict[str, Any]]) -> bool:
        """Ask the zygote to run the manifest checks that need the modules' code.

        The zygote imports the entry modules for that, which is also the preload. Collect the
        answer with `wait_check()`; False when the zygote is gone already.
        """
        assert self._sock is not None and self._ready is None
        try:
            self._sock.send(json.dumps({"check": modules}, default=str).encode())
        except OSError:
            return False
        return True

    def wait_check(self, timeout: float = 60.0) -> list[list[dict[str, Any]]] | None:
        """The findings of `send_check()` per module (blocking); None when the zygote died or
        took longer than `timeout`: the caller checks in its own process then."""
        assert self._sock is not None
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            if not select.select([self._sock], [], [], left)[0]:
                break
            try:
                data = self._sock.recv(1 << 20)
            except BlockingIOError:
                continue
            except OSError:
                data = b""
            if not data:
                self._dead = True
                return None
            msg = json.loads(data)
            self._seen_ready |= bool(msg.get("ready"))
            if "checked" in msg:
                self.threads = int(msg.get("threads", 1))
                self._safe = self.threads <= 1
                return list(msg["checked"])
        return None

    def attach(self, loop: asyncio.AbstractEventLoop, preload: list[str] | None = None) -> None:
        """Start serving on `loop`; `preload` entry modules are imported before any fork
        (unless `check()` imported them already)."""
        assert self._sock is not None
        self._ready = loop.create_future()
        self._preloaded = loop.create_future()
        loop.add_reader(self._sock.fileno(), self._on_reply)
        if self._dead:
            self._ready.set_result(False)
            self._preloaded.set_result(False)
            return
        if self._seen_ready:
            self._ready.set_result(True)
        if self._safe is not None:
            self._preloaded.set_result(self._safe)
        elif preload:
            self._sock.send(json.dumps({"preload": preload}).encode())
        else:
            self._preloaded.set_result(True)

    async def usable(self) -> bool:
        """Ready, and single-threaded after the preload (else forking it is not safe)."""
        assert self._ready is not None and self._preloaded is not None
        if self._dead or self._sock is None:
            return False
        try:
            async with asyncio.timeout(30):
                ok = await asyncio.shield(self._ready)
            if not ok:
                return False
            async with asyncio.timeout(60):
                return await asyncio.shield(self._preloaded)
        except TimeoutError:
            return False

    def _on_reply(self) -> None:
        assert self._sock is not None
        try:
            data = self._sock.recv(1 << 16)
        except BlockingIOError:
            return
        except OSError:
            data = b""
        if not data:  # the zygote is gone: fail every waiter
            self._dead = True
            asyncio.get_running_loop().remove_reader(self._sock.fileno())
            for fut in self._waiting.values():
                if not fut.done():
                    fut.set_exception(RuntimeError("zygote exited"))
            for f in (self._ready, self._preloaded):
                if f is not None and not f.done():
                    f.set_result(False)
            return
        msg = json.loads(data)
        if msg.get("ready") and self._ready is not None and not self._ready.done():
            self._ready.set_result(True)
        elif "preloaded" in msg and self._preloaded is not None and not self._preloaded.done():
            self._preloaded.set_result(msg.get("threads", 1) <= 1)
        elif (fut := self._waiting.pop(msg.get("id", -1), None)) is not None and not fut.done():
            fut.set_result(int(msg["pid"]))

    async def spawn(self, argv: list[str], env: dict[str, str], cwd: str) -> ForkedProcess:
        assert self._sock is not None
        loop = asyncio.get_running_loop()
        rid = next(self._ids)
        fut: asyncio.Future[int] = loop.create_future()
        self._waiting[rid] = fut
        r, w = os.pipe()
        try:
            socket.send_fds(self._sock, [json.dumps({"id": rid, "argv": argv, "env": env,
                                                     "cwd": cwd}).encode()], [w])
        except OSError:
            os.close(r)
            self._waiting.pop(rid, None)
            raise
        finally:
            os.close(w)
        try:
            async with asyncio.timeout(10):
                pid = await fut
        except BaseException:
            os.close(r)
            raise
        proc = ForkedProcess(pid, r, loop)
        await proc.start_reading(loop)
        return proc

    def close(self) -> None:
        if self._sock is not None:
            try:
                asyncio.get_running_loop().remove_reader(self._sock.fileno())
            except (ValueError, RuntimeError):
                pass
            self._sock.close()  # the zygote reads EOF and exits
            self._sock = None
        if self.pid and not _reaped(self.pid, 2.0):
            os.kill(self.pid, signal.SIGKILL)
            _reaped(self.pid, None)
        self.pid = 0


def _reaped(pid: int, timeout: float | None) -> bool:
    """Wait for our child `pid` (up to `timeout` s; None: for ever); True once it is reaped."""
    deadline = None if timeout is None else time.monotonic() + timeout
    while True:
        try:
            done, _status = os.waitpid(pid, 0 if deadline is None else os.WNOHANG)
        except ChildProcessError:
            return True  # reaped already
        if done:
            return True
        if deadline is not None and time.monotonic() > deadline:
            return False
        time.sleep(0.005)
