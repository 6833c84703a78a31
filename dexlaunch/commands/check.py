"""`dexlaunch check MANIFEST`: every error of a manifest, with file:line (thesis 5.1)."""

from __future__ import annotations

import argparse

HELP = """\
Check MANIFEST (and the files it includes) without starting anything: YAML syntax, the schema,
duplicate names, unknown computers and topics, entry points that do not exist (named as
missing), and each module's parameters against that module's own parameter model. Every
problem is listed with file:line and the offending value. Exit code 0 when it is good, 2 when
not.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("check", help="validate a manifest, listing every error with its line",
                       description=HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("manifest", help="the session's YAML manifest")
    p.add_argument("--no-entries", action="store_true",
                   help="do not import entry points (schema and names only)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dexlaunch.errors import report_manifest_error
    from dexlaunch.manifest import ManifestError, load_manifest

    try:
        man = load_manifest(args.manifest, entries=not args.no_entries)
    except ManifestError as exc:
        return report_manifest_error(exc, args.manifest, tail="see above")
    mods = man.all_modules()
    print(f"{args.manifest}: ok: session {man.session}, {len(man.computers)} computers, "
          f"{len(mods)} modules")
    for c in man.computers:
        names = [m.name for m in mods if m.computer == c.name]
        print(f"  {c.name} ({', '.join(c.listen)}): {', '.join(names) or '-'}")
    return 0
