"""`dexlaunch up MANIFEST`: start and supervise the modules of this computer (thesis 5.1)."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dexlaunch.manifest.model import Manifest
    from dexlaunch.supervisor.forked import Zygote

HELP = """\
Start the modules of one computer of MANIFEST, each as its own OS process, and supervise them:
restart by policy, kill and restart a module whose heartbeat stops (watchdog), shut down in
order on Ctrl-C or SIGTERM (SIGTERM, grace period, SIGKILL). Modules die with the launcher even
when it is SIGKILLed. The launcher holds this computer's router-mode Zenoh session on the
manifest's listen endpoints.

The computer is the one whose hostnames match this machine, or --computer NAME; `--computer
all` runs every module of the manifest here. A live table is shown on a terminal; otherwise one
line per event and every module output line. Module output is also kept in LOG_DIR/NAME.log.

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
    p.add_argument("--duration", type=float, metavar="S", help="run S seconds, then shut down")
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

    from dexlaunch.supervisor.forked import Zygote

    gc.disable()  # until the loop runs: the imports make no garbage worth collecting
    # Recorders store the session's manifest in every log's metadata (logs/recorder.py).
    os.environ.setdefault("DEX_MANIFEST", str(Path(args.manifest).resolve()))

    zygote = None
    if not args.no_zygote:
        try:  # first thing: it imports the runtime while we read the manifest
            zygote = Zygote.launch()
        except OSError as exc:
            print(f"dexlaunch: no zygote ({exc}); modules start as fresh interpreters")
    try:
        return _run(args, zygote)
    finally:
        if zygote is not None:
            zygote.close()


def _check(args: argparse.Namespace, zygote: Zygote | None) -> tuple[Manifest, Zygote | None]:
    """The manifest, checked in full; the zygote runs the checks that import modules' code.

    Meanwhile this process imports the supervisor (zenoh, the bus), on the other core.
    Raises ManifestError.
    """
    from dexlaunch.manifest.entries import Finding, check_request
    from dexlaunch.manifest.load import read_manifest

    draft = read_manifest(args.manifest)
    reqs = draft.requests()
    sent = zygote is not None and zygote.send_check(reqs)
    import dexlaunch.supervisor.launcher  # noqa: F401 - the heavy part, while the zygote checks

    found = zygote.wait_check() if zygote is not None and sent else None
    if found is None:
        if zygote is not None:  # it died or hung: check here, start modules by exec
            print("dexlaunch: the zygote did not answer; modules start as fresh interpreters")
            zygote.close()
            zygote = None
        draft.add_findings([check_request(r) for r in reqs])
    else:
        draft.add_findings([[Finding.from_json(f) for f in fs] for fs in found])
    return draft.result(), zygote


def _run(args: argparse.Namespace, zygote: Zygote | None) -> int:
    import asyncio
    import sys
    import tempfile
    from pathlib import Path

    from dexlaunch.errors import report_manifest_error
    from dexlaunch.manifest import ManifestError

    try:
        man, zygote = _check(args, zygote)
    except ManifestError as exc:
        return report_manifest_error(exc, args.manifest)
    from dexlaunch.manifest.model import check_endpoint
    from dexlaunch.placement import PlacementError, placement
    from dexlaunch.supervisor.launcher import Launcher
    from dexlaunch.supervisor.report import PlainReport, TableReport

    try:
        for ep in args.listen or []:
            check_endpoint(ep, allow_any_port=False)
        only = [s.strip() for s in args.only.split(",") if s.strip()] if args.only else None
        place = placement(man, args.computer, only, args.listen)
    except (PlacementError, ValueError) as exc:
        print(f"error: {args.manifest}: {exc}", file=sys.stderr)
        return 2
    log_dir = Path(args.log_dir or Path(tempfile.gettempdir()) / "dexlaunch" / man.session)
    names = ", ".join(c.name for c in place.computers)
    if sys.stdout.isatty() and not args.plain:
        report: PlainReport | TableReport = TableReport(
            f"dexlaunch up {args.manifest}: session {man.session}, computer {names}; "
            f"logs in {log_dir}; Ctrl-C to stop")
    else:
        report = PlainReport()
        report.event(None, f"session {man.session}, computer {names}: "
                     f"{len(place.modules)} modules; logs in {log_dir}")
    launcher = Launcher(place, log_dir=log_dir, emit=report.event, echo=report.echo,
                        display=report.run if isinstance(report, TableReport) else None,
                        zygote=zygote)
    import gc

    gc.freeze()  # the imported modules stay out of every later collection (idle CPU)
    gc.enable()
    code = asyncio.run(launcher.run(args.duration))
    if isinstance(report, TableReport):
        print("\n".join(report.events))
    return code
