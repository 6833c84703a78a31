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
  dexlaunch up manifests/sim_detectors.yaml   the whole simulated stack with its road detectors
  DEX_CONNECT=tcp/127.0.0.1:7448 dexlaunch ps  (another terminal) every module of that session
  dexlaunch echo dex/vehicle/state            print messages of one topic
Run `dexlaunch COMMAND --help` for the options of each command.
"""


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or of command `only` alone (if there is one by that name).

    Importing every command file costs tens of ms (some import their libraries at the top):
    `dexlaunch up` must not pay that before it starts its zygote.
    """
    parser = argparse.ArgumentParser(
        prog="dexlaunch",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    names = sorted(m.name for m in pkgutil.iter_modules(commands.__path__))
    names = [n for n in names if not n.startswith("_")]
    if only and (file := only.replace("-", "_")) in names:
        names = [file]  # the file of that command (if it registers another name, argparse says)
    for name in names:
        mod = importlib.import_module(f"dexlaunch.commands.{name}")
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from dexlaunch.trace import mark

    mark("cli: main")
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(argv[0] if argv else None)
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
