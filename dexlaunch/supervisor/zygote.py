"""A zygote: one process that imports the module runtime once and forks every module from it.

Importing the runtime (numpy, pydantic, the message models, zenoh) costs each module about
0.3 s of CPU; twelve modules starting at once on two cores spent seconds only importing. The
launcher imports it anyway (it needs all of it but the entries), so the zygote is a fork of the
launcher made right after those imports (`forked.Zygote.fork`): single-threaded
(OPENBLAS_NUM_THREADS=1 while numpy loads), no Zenoh session, no event loop. It forks a
process per request, which then imports nothing. openpilot's manager pre-imports its Python
processes for the same reason (thesis 5.1 asks for a fast DEXLAUNCH; this is how we get one).

Each module is still its own OS process and the launcher's own child: the zygote double-forks
and the launcher is a child subreaper (PR_SET_CHILD_SUBREAPER), so the module is reparented to
the launcher, which waits for it through a pidfd. The module makes itself a session leader and
sets PR_SET_PDEATHSIG=SIGKILL once its parent is the launcher: it dies with the launcher.

Protocol (SOCK_SEQPACKET): the zygote says {"ready"} once it serves. The
launcher may send {"check": [module, ...]} (`dexlaunch.manifest.entries.module_request`): the
zygote imports every entry module (a camera detector's cv2 alone costs 0.25 s), validates its
parameters and topic names, and answers {"checked": [[finding, ...], ...], "threads"}; so the
launcher itself never imports a module's code. {"preload": [module, ...]} only imports the
entry modules and answers {"preloaded", "threads"}. For each module the
launcher sends {"id", "argv", "env", "cwd"} with the write end of the module's output pipe as an
SCM_RIGHTS fd; the forked module answers {"id", "pid"}.
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import json
import os
import select
import signal
import socket
import sys
from collections.abc import Iterator

from dexlaunch.trace import mark

PR_SET_PDEATHSIG = 1
PR_SET_NAME = 15
ZYGOTE_NAME = "dex-zygote"  # its name in top and `ps -o comm` (modules are dex:<module>)


def _wait_reparented(libc: ctypes.CDLL, launcher: int, timeout_s: float = 5.0) -> None:
    """Wait until the intermediate process has exited and we are the launcher's child.

    The kernel sends the parent-death signal after the reparenting, so the wait is one
    blocking call (polling getppid cost about 1.5 ms of CPU per module on a loaded machine).
    """
    sig = signal.SIGUSR2
    signal.pthread_sigmask(signal.SIG_BLOCK, {sig})
    libc.prctl(PR_SET_PDEATHSIG, sig, 0, 0, 0)
    if os.getppid() != launcher:  # else the intermediate is gone already
        signal.sigtimedwait({sig}, timeout_s)
    libc.prctl(PR_SET_PDEATHSIG, 0, 0, 0, 0)
    signal.sigtimedwait({sig}, 0)  # one that came after the check, so it is not left pending
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {sig})


class _Batch:
    """Modules forked one after the other start together, once the last of them is forked.

    Modules that ran at once took the CPU from the zygote while it was still forking: on
    2 cores, its 12 forks (2.4 ms of CPU each) took a median 280 ms, mostly waiting for a CPU
    (/proc/PID/schedstat), and 140 ms with the modules held back. From the router's opening
    to all 12 live: 80 ms sooner, median of 7 paired runs (6 sooner). Each module of a batch
    first reads one byte from `r`; the zygote writes one per module once no other request is
    waiting.
    """

    def __init__(self) -> None:
        self.r = self.w = -1
        self.size = 0

    def join(self) -> tuple[int, int]:
        if self.r < 0:
            self.r, self.w = os.pipe()
        self.size += 1
        return self.r, self.w

    def release(self) -> None:
        if self.r < 0:
            return
        os.write(self.w, b"g" * self.size)
        os.close(self.r)
        os.close(self.w)
        self.r = self.w = -1
        self.size = 0


def _wait_batch(go: tuple[int, int], timeout_s: float = 2.0) -> None:
    """Until the zygote says go (bounded: a zygote that died mid-batch holds nobody)."""
    r, w = go
    os.close(w)
    if select.select([r], [], [], timeout_s)[0]:
        os.read(r, 1)
    os.close(r)


def _child(req: dict, out_fd: int, sock: socket.socket, launcher: int,
           go: tuple[int, int]) -> None:
    """In the module process: become the launcher's, rewire stdio, run the runtime."""
    sock.close()
    mark("child start")
    _wait_batch(go)
    signal.signal(signal.SIGCHLD, signal.SIG_DFL)  # the zygote ignores it; a module must not
    signal.signal(signal.SIGINT, signal.default_int_handler)  # nor this one
    libc = ctypes.CDLL(None)
    _wait_reparented(libc, launcher)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    argv = req["argv"]
    name = argv[argv.index("--name") + 1] if "--name" in argv[:-1] else "module"
    libc.prctl(PR_SET_NAME, ctypes.c_char_p(f"dex:{name}"[:15].encode()), 0, 0, 0)  # for top/ps
    if os.getppid() != launcher:
        os._exit(1)
    os.setsid()
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.dup2(out_fd, 1)
    os.dup2(out_fd, 2)
    os.close(devnull)
    os.close(out_fd)
    os.environ.clear()
    os.environ.update(req["env"])
    os.chdir(req["cwd"])
    sys.stdout.reconfigure(line_buffering=True)  # type: ignore[union-attr]
    import random

    random.seed()
    gc.enable()
    code = 1
    try:
        from topics.runtime.__main__ import main

        mark(f"module {name}: forked")
        sys.argv = ["python -m topics.runtime", *req["argv"]]
        code = main(req["argv"], mark=lambda what: mark(f"module {name}: {what}"))
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except BaseException:  # noqa: BLE001 - report like an interpreter would, then exit
        import traceback

        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def threads() -> int:
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return 1


@contextlib.contextmanager
def one_blas_thread() -> Iterator[None]:
    """OPENBLAS_NUM_THREADS=1 while the block imports, then as it was (for exec'd modules).

    OpenBLAS starts its thread pool when its library loads, and a process with threads cannot
    be forked safely: numpy's loads in the launcher, and cv2 bundles its own, which loads with
    the first detector or camera entry. Before this held for the entries too, every manifest
    with a cv2 module left the zygote with two threads, and all its modules were exec'd."""
    blas = os.environ.get("OPENBLAS_NUM_THREADS")
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    try:
        yield
    finally:
        if blas is None:
            del os.environ["OPENBLAS_NUM_THREADS"]
        else:
            os.environ["OPENBLAS_NUM_THREADS"] = blas


def preload(modules: list[str]) -> dict:
    """Import the manifest's entry modules (cv2 and all) once, for every fork to share.

    A module that starts a thread at import would make forking unsafe: the answer says how
    many threads there are, and the launcher stops using the zygote if there is more than one.
    """
    import importlib

    with one_blas_thread():
        for name in modules:
            try:
                importlib.import_module(name)
            except Exception:  # noqa: BLE001 - `check` reports broken entries; the fork will too
                pass
    return {"preloaded": len(modules), "threads": threads()}


def check(reqs: list[dict]) -> dict:
    """The manifest checks that need the modules' code (the launcher maps them to file:line)."""
    from dexlaunch.manifest.entries import check_request

    with one_blas_thread():
        found = [[f.to_json() for f in check_request(r)] for r in reqs]
    return {"checked": found, "threads": threads()}


def serve(fd: int, launcher: int) -> None:
    """The zygote's loop, in a fork of the launcher `launcher` (until the launcher closes `fd`)."""
    ctypes.CDLL(None).prctl(PR_SET_NAME, ctypes.c_char_p(ZYGOTE_NAME.encode()), 0, 0, 0)
    sock = socket.socket(fileno=fd)
    # The intermediate processes are reaped by the kernel: the next fork need not wait for one.
    signal.signal(signal.SIGCHLD, signal.SIG_IGN)
    # Ctrl-C is the launcher's to handle (it stops the zygote itself); a SIGINT to the whole
    # group, or to every process with the launcher's command line, printed a traceback here.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    gc.disable()  # imports make no garbage worth collecting; each collection costs CPU
    import topics.runtime.__main__  # noqa: F401 - imported by the launcher already

    try:
        sock.send(json.dumps({"ready": True}).encode())
    except OSError:
        return  # the launcher is gone already (bad manifest, or it stopped)
    batch = _Batch()
    while True:
        if not select.select([sock], [], [], 0)[0]:
            batch.release()  # no more requests waiting: the modules forked so far may run
        try:
            msg, fds, _flags, _addr = socket.recv_fds(sock, 1 << 20, 1)
        except (ConnectionError, OSError):
            return
        if not msg:
            return  # the launcher closed its end
        req = json.loads(msg)
        if "preload" in req:
            sock.send(json.dumps(preload(req["preload"])).encode())
            continue
        if "check" in req:
            sock.send(json.dumps(check(req["check"]), default=repr).encode())
            mark("zygote: checked")
            continue
        sys.stdout.flush()
        sys.stderr.flush()
        # The module's collector would write to every object's header, copying the pages it
        # shares with us: it only looks at what the module itself makes.
        gc.freeze()
        mark("zygote: fork")
        go = batch.join()
        mid = os.fork()
        if mid == 0:
            pid = os.fork()
            if pid == 0:
                _child(req, fds[0], sock, launcher, go)
            try:
                sock.send(json.dumps({"id": req["id"], "pid": pid}).encode())
            finally:
                os._exit(0)
        os.close(fds[0])

