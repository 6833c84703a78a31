"""The `dexlaunch` command line.

Every sub-command lives in its own file under `dexlaunch/commands/` and exposes
`register(subparsers)`, which adds its parser and sets `func` (a callable taking the parsed
`argparse.Namespace` and returning an exit code). Command files import heavy libraries (zenoh,
cv2, mcap) inside their `func`, so `dexlaunch --help` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from dexlaunch import commands

DESCRIPTION = """\
DEXTER lane detection stack: launch, supervise, inspect, record and replay.

Typical use:
  dexlaunch up manifests/sim.yaml     run the whole simulated stack on this machine
  dexlaunch ps                        see every module of the session
  dexlaunch echo dex/vehicle/state    print messages of one topic
Run `dexlaunch COMMAND --help` for the options of each command.
"""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dexlaunch",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"dexlaunch.commands.{info.name}")
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # `dexlaunch ... | head`: the reader left; not an error of ours
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
