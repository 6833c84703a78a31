"""`dexlaunch ps`: every module on every computer of a live session (thesis 5.1)."""

from __future__ import annotations

import argparse

from dexlaunch.commands._args import positive
from dexlaunch.commands._connect import add_connect, endpoint_problem
from dexlaunch.commands._connect import endpoints as session_endpoints

HELP = """\
Show every module on every computer of a live session: state, pid, uptime, restarts, output
rates against the topic registry's expected rates (a '!' marks one below 80%), stale inputs,
dropped and malformed message counts, CPU. Built from liveliness tokens and the modules' 1 Hz
statuses; modules a launcher gave up on show as failed. Needs no launcher here: it dials a
launcher given by --connect, or the launchers of MANIFEST, or $DEX_CONNECT, or
tcp/127.0.0.1:7447.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ps", help="show every module of a live session",
                       description=HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("manifest", nargs="?", help="dial the launchers of this manifest")
    add_connect(p)
    p.add_argument("--json", action="store_true", help="one JSON object, for scripts")
    p.add_argument("--wait", type=positive, default=1.3, metavar="S",
                   help="how long to listen for statuses (default 1.3 s; they come at 1 Hz)")
    p.set_defaults(func=run)


def endpoints(args: argparse.Namespace) -> list[str] | str:
    """The endpoints to dial, or an error text ('' once it is printed)."""
    if args.connect or not args.manifest:
        return endpoint_problem(args) or session_endpoints(args)
    from dexlaunch.errors import report_manifest_error
    from dexlaunch.manifest import ManifestError, load_manifest
    from dexlaunch.supervisor.launcher import local_endpoint

    try:
        man = load_manifest(args.manifest, entries=False)
    except ManifestError as exc:
        report_manifest_error(exc, args.manifest, tail="cannot dial its launchers")
        return ""
    return [local_endpoint(ep) for c in man.computers for ep in c.listen]


def run(args: argparse.Namespace) -> int:
    import sys

    eps = endpoints(args)
    if isinstance(eps, str):
        if eps:
            print(f"error: {eps}", file=sys.stderr)
        return 2
    from dexlaunch.client import NoLauncher
    from dexlaunch.session_view import collect
    from dexlaunch.status_table import printable, render

    try:
        view = collect(eps, args.wait)
    except NoLauncher as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        from dexlaunch.jsonsafe import dumps

        print(dumps({"launchers": view.launchers, "modules": [r.to_json() for r in view.rows]}))
    else:
        print(f"launchers: {', '.join(map(printable, view.launchers)) or 'none seen'}")
        print("\n".join(render(view.rows)))
    return 0
