"""`dexlaunch attach MANIFEST MODULE`: run one module in this terminal, in its live slot."""

from __future__ import annotations

import argparse

HELP = """\
Run MODULE of MANIFEST in the foreground of this terminal (for a debugger, or a changed
version) and take over its slot in the live session. The launcher that owns the module stops
its copy while this one lives and restarts its own when this one exits or dies. The attached
copy starts only after the owner's copy is gone, so two copies never publish at once.
Parameters may be changed with --param KEY=VALUE (VALUE read as YAML); they are checked
against the module's parameter model first. Exit code: the module's.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("attach", help="run one module of a live session in this terminal",
                       description=HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("manifest", help="the session's YAML manifest")
    p.add_argument("module", help="the module's name in the manifest")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                   help="change one parameter (repeatable)")
    p.add_argument("--connect", action="append", metavar="ENDPOINT",
                   help="launcher to dial (default: the module's computer's listen endpoints)")
    p.add_argument("--pdb", action="store_true", help="run the module under python -m pdb")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import sys

    from pydantic import ValidationError

    from dexlaunch.attach import Attach, AttachError, parse_overrides
    from dexlaunch.client import NoLauncher, open_client
    from dexlaunch.errors import report_manifest_error
    from dexlaunch.manifest import ManifestError, load_manifest
    from dexlaunch.supervisor.launcher import local_endpoint
    from topics.runtime import EntryError, load_entry

    try:
        man = load_manifest(args.manifest)
    except ManifestError as exc:
        return report_manifest_error(exc, args.manifest)
    specs = {m.name: m for m in man.all_modules()}
    if args.module not in specs:
        print(f"error: {args.manifest}: no module {args.module!r}; modules: "
              f"{', '.join(specs)}", file=sys.stderr)
        return 2
    spec = specs[args.module]
    try:
        params = {**spec.params, **parse_overrides(args.param)}
        load_entry(spec.entry).Params.model_validate(params)
    except (AttachError, EntryError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ValidationError as exc:
        for err in exc.errors():
            where = ".".join(str(p) for p in err["loc"])
            print(f"error: {spec.name} ({spec.entry}) parameter {where}: {err['msg']} "
                  f"(value: {err.get('input')!r})", file=sys.stderr)
        return 2
    comp = man.computer(spec.computer)
    connect = args.connect or [local_endpoint(ep) for ep in comp.listen]
    att = Attach(spec, params, connect, shm=comp.shm)
    try:
        bus = open_client(connect)
    except NoLauncher as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    try:
        try:
            att.take_slot(bus)
        except AttachError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        print(f"dexlaunch attach: {spec.name} is ours; running it here (Ctrl-C ends it)",
              file=sys.stderr)
        code = att.run_foreground([sys.executable, "-m", "pdb"] if args.pdb else None)
        att.release()
        if code < 0:  # killed by a signal: the shell's 128 + N (sys.exit(-9) gave 247)
            print(f"dexlaunch attach: {spec.name} was killed by signal {-code}", file=sys.stderr)
            return 128 - code
        return code
    finally:
        bus.close()
