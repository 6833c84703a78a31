"""`dexlaunch up MANIFEST`: start and supervise the modules of this computer (thesis 5.1)."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from dexlaunch.commands._args import positive

if TYPE_CHECKING:
    from pathlib import Path

    from dexlaunch.manifest.model import Manifest
    from dexlaunch.supervisor.forked import Zygote
    from dexlaunch.supervisor.launcher import Placement

HELP = """\
Start the modules of one computer of MANIFEST, each as its own OS process, and supervise them:
restart by policy, kill and restart a module whose heartbeat stops (watchdog), shut down in
order on Ctrl-C or SIGTERM (SIGTERM, grace period, SIGKILL). Modules die with the launcher even
when it is SIGKILLed. The launcher holds this computer's router-mode Zenoh session on the
manifest's listen endpoints.

The computer is the one whose hostnames match this machine, or --computer NAME; `--computer
all` runs every module of the manifest here. A live table is shown on a terminal; otherwise one
line per event and every module output line. Module output is also kept in LOG_DIR/NAME.log;
on a terminal, what a module that ends the session printed last (the simulator's scorecard) is
shown when the session ends.

Exit code: 0 when no module failed, 1 when one crashed, was killed by its watchdog or given up
on, 2 for a bad manifest (nothing is started then).
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("up", help="start and supervise the modules of this computer",
                       description=HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("manifest", help="the session's YAML manifest")
    p.add_argument("--computer", metavar="NAME|all",
                   help="which computer this is (default: by hostname)")
    p.add_argument("--only", metavar="M,...", help="start only these modules")
    p.add_argument("--duration", type=positive, metavar="S", help="run S seconds, then shut down")
    p.add_argument("--listen", action="append", metavar="ENDPOINT",
                   help="override the router's listen endpoints (e.g. for --computer all)")
    p.add_argument("--log-dir", metavar="DIR",
                   help="module output files (default: $TMPDIR/dexlaunch/SESSION)")
    p.add_argument("--plain", action="store_true", help="plain lines even on a terminal")
    p.add_argument("--no-zygote", action="store_true",
                   help="start each module as a fresh interpreter instead of forking it from a "
                        "zygote that imported the runtime once (slower start)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import gc
    import os
    from pathlib import Path

    gc.disable()  # until the loop runs: the imports make no garbage worth collecting
    # Recorders store the session's manifest in every log's metadata (logs/recorder.py).
    os.environ.setdefault("DEX_MANIFEST", str(Path(args.manifest).resolve()))
    holder: list[Zygote] = []
    try:
        return _run(args, holder)
    finally:
        for zygote in holder:
            zygote.close()


def _import_runtime() -> None:
    """What the launcher needs (zenoh, the bus, the message models, numpy), which is also all
    that a module needs but its entry: a zygote forked after this imports none of it again.

    OpenBLAS starts its threads when numpy loads, and a process with threads cannot be forked
    safely: numpy loads with one (`one_blas_thread`).
    """
    from dexlaunch.supervisor.zygote import one_blas_thread

    with one_blas_thread():
        import dexlaunch.supervisor.launcher  # noqa: F401
        import topics.runtime.__main__  # noqa: F401 - what each module runs


def _fork_zygote() -> Zygote | None:
    from dexlaunch.supervisor.forked import Zygote

    try:
        return Zygote.fork()
    except OSError as exc:
        print(f"dexlaunch: no zygote ({exc}); modules start as fresh interpreters")
        return None


def _check(args: argparse.Namespace, holder: list[Zygote]) -> tuple[Manifest, Placement | ValueError]:
    """The manifest, checked in full, and what this computer starts of it (or why that cannot
    be worked out). The zygote, forked once the launcher has imported the runtime, runs the
    checks that import the modules' code (and keeps it for every fork); the modules that start
    here also get their preflight check.

    Puts the zygote in `holder` (for the caller to close); raises ManifestError.
    """
    from dexlaunch.manifest.entries import Finding, check_request
    from dexlaunch.manifest.load import read_manifest
    from dexlaunch.trace import mark

    draft = read_manifest(args.manifest)
    reqs = draft.requests()
    mark("launcher: manifest read")
    _import_runtime()
    mark("launcher: runtime imported")
    place = _placement(draft.manifest, args)
    here = set() if isinstance(place, ValueError) else {m.name for m in place.modules}
    for req in reqs:
        req["preflight"] = req["name"] in here
    zygote = None if args.no_zygote else _fork_zygote()
    mark("launcher: zygote forked")
    found = None
    if zygote is not None:
        holder.append(zygote)
        found = zygote.wait_check() if zygote.send_check(reqs) else None
    mark("launcher: check answered")
    if found is None:
        if zygote is not None:  # it died or hung: check here, start modules by exec
            print("dexlaunch: the zygote did not answer; modules start as fresh interpreters")
            zygote.close()
            holder.clear()
        draft.add_findings([check_request(r) for r in reqs])
    else:
        draft.add_findings([[Finding.from_json(f) for f in fs] for fs in found])
        if zygote is not None and zygote.threads > 1:
            print(f"dexlaunch: the zygote has {zygote.threads} threads after importing the modules' "
                  "code (one of them starts a thread at import); modules start as fresh interpreters")
    return draft.result(), place


def _only(args: argparse.Namespace) -> list[str] | None:
    if args.only is None:
        return None
    names = [s.strip() for s in args.only.split(",") if s.strip()]
    if not names:  # "--only ," would start everything: the opposite of what was asked
        raise ValueError(f"--only {args.only!r} names no module")
    return names


def _usable_dir(path: Path) -> str:
    """Why the launcher cannot keep its modules' logs in `path`, or '' (checked before any
    process starts: an unusable --log-dir gave a traceback once the router was open)."""
    import tempfile

    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".dexlaunch-probe-"):
            pass
    except OSError as exc:
        return exc.strerror or str(exc)
    return ""


def _placement(man: Manifest | None, args: argparse.Namespace) -> Placement | ValueError:
    """What `up` starts on this computer, or the error that says why it cannot tell (a bad
    --listen endpoint or computer; reported once the manifest itself is known to be good).
    Worked out once: it may look up this host's name (getfqdn can wait on DNS)."""
    from dexlaunch.manifest.model import check_endpoint
    from dexlaunch.placement import placement

    if man is None:  # the manifest is bad: draft.result() reports it
        return ValueError("no manifest")
    try:
        for ep in args.listen or []:
            check_endpoint(ep, allow_any_port=False)
        return placement(man, args.computer, _only(args), args.listen)
    except ValueError as exc:  # PlacementError is one
        return exc


def _run(args: argparse.Namespace, holder: list[Zygote]) -> int:
    import asyncio
    import sys
    import tempfile
    from pathlib import Path

    from dexlaunch.errors import report_manifest_error
    from dexlaunch.manifest import ManifestError

    try:
        man, place = _check(args, holder)
    except ManifestError as exc:
        return report_manifest_error(exc, args.manifest)
    from dexlaunch.supervisor.launcher import Launcher
    from dexlaunch.supervisor.output import LineWriter
    from dexlaunch.supervisor.report import PlainReport, TableReport

    if isinstance(place, ValueError):
        print(f"error: {args.manifest}: {place}", file=sys.stderr)
        return 2
    log_dir = Path(args.log_dir or Path(tempfile.gettempdir()) / "dexlaunch" / man.session)
    if why := _usable_dir(log_dir):
        print(f"error: {'--log-dir ' if args.log_dir else 'log folder '}{log_dir}: {why}",
              file=sys.stderr)
        return 2
    names = ", ".join(c.name for c in place.computers)
    out = LineWriter(sys.stdout)  # never blocks the launcher's loop (supervisor/output.py)
    if sys.stdout.isatty() and not args.plain:
        report: PlainReport | TableReport = TableReport(
            f"dexlaunch up {args.manifest}: session {man.session}, computer {names}; "
            f"logs in {log_dir}; Ctrl-C to stop", out)
    else:
        report = PlainReport(out)
        report.event(None, f"session {man.session}, computer {names}: "
                     f"{len(place.modules)} modules; logs in {log_dir}")
    launcher = Launcher(place, log_dir=log_dir, emit=report.event, echo=report.echo,
                        display=report.run if isinstance(report, TableReport) else None,
                        zygote=holder[0] if holder else None)
    import gc

    gc.freeze()  # the imported modules stay out of every later collection (idle CPU)
    gc.enable()
    code = asyncio.run(launcher.run(args.duration))
    import signal

    # Every module is stopped: a late Ctrl-C must not turn the exit into a traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if isinstance(report, TableReport):
        out.write("\n" + "\n".join([*report.events, *report.final_lines()]) + "\n")  # below the last table
    out.close()
    return code
