"""`dexlaunch play`: republish logs with their timing, and a scroll bar (thesis 5.1 playback)."""

from __future__ import annotations

import argparse

from dexlaunch.commands._connect import add_bus_args
from logs.cliutil import parse_seconds, positive

DESCRIPTION = """\
Republish one or more logs (e.g. the files of one batch) with their original relative timing,
and publish the log time on dex/clock so modules run on it.

In a terminal the scroll bar takes keys:
  space pause/resume   <-/-> seek 1 s   shift+<-/-> 10 s   up/down rate x2 / /2
  .  step one message  type a time (12.5, 1:02) then Enter to jump there   q quit
When stdout is not a terminal it prints one progress line a second.

Develop a module against a log: --exclude its recorded outputs and run the module live; it
recomputes them from the played inputs.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("play", help="play logs back onto the bus", description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("files", nargs="+", metavar="FILE", help=".mcap files, played as one")
    p.add_argument("--rate", type=positive, default=1.0, help="speed factor (default: 1)")
    p.add_argument("--start", type=parse_seconds, default=0.0, metavar="T",
                   help="start T seconds into the log (s, m:ss or h:mm:ss)")
    p.add_argument("--end", type=parse_seconds, default=None, metavar="T",
                   help="stop T seconds into the log")
    p.add_argument("--loop", action="store_true", help="start again at the end")
    p.add_argument("--topics", nargs="+", default=[], metavar="GLOB", help="play only these")
    p.add_argument("--exclude", nargs="+", default=[], metavar="GLOB",
                   help="leave these out (e.g. a module's outputs, to recompute them live)")
    p.add_argument("--paused", action="store_true", help="start paused")
    p.add_argument("--clock", action=argparse.BooleanOptionalAction, default=True,
                   help="publish the log time on dex/clock (default: on)")
    p.add_argument("--with-status", action="store_true",
                   help="also play the recorded dex/status/* (off: they would look like live modules)")
    p.add_argument("--delay", type=float, default=0.5, metavar="S",
                   help="wait S seconds after joining the bus, so subscribers are found (default: 0.5)")
    add_bus_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import signal
    import sys
    import threading
    import time

    from dexlaunch.commands._connect import bus_from_args
    from logs.cliutil import fail, warn
    from logs.player import Player, PlayOptions
    from logs.reader import LogOpenError, LogReader
    from logs.select import TopicFilter, unlogged_topics
    from logs.sender import BusSender, ClockThread
    from logs.tui import run_plain, run_tty, terminal_width

    readers: list[LogReader] = []
    try:
        for path in args.files:
            readers.append(LogReader(path))
    except LogOpenError as exc:
        for r in readers:
            r.close()
        return fail(str(exc))
    damage_at_open = {r.path: r.damage for r in readers}
    for r in readers:
        if r.damage:
            warn(f"{r.path}: {r.damage}; playing up to there")
    if not any(r.contents.chunks for r in readers):
        return fail(f"no messages in {', '.join(args.files)}", 1)
    exclude = [*args.exclude, *unlogged_topics(), *([] if args.with_status else ["dex/status/**"])]
    keep = TopicFilter(args.topics, exclude)
    opts = PlayOptions(rate=args.rate, start_s=args.start, end_s=args.end, loop=args.loop,
                       paused=args.paused)
    bus = bus_from_args(args)
    sender = BusSender(bus.session)
    player = Player(readers, sender.send, keep, opts, prepare=sender.prepare)
    clock = (ClockThread(bus.session, lambda: (player.position(), player.rate, player.paused))
             if args.clock else None)
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGHUP):  # end cleanly, so the terminal is restored
        signal.signal(sig, lambda *_: stop.set())
    try:
        time.sleep(max(0.0, args.delay))
        if sys.stdin.isatty() and sys.stdout.isatty():
            run_tty(player, sys.stdout, sys.stdin.fileno(), stop, terminal_width)
        else:
            run_plain(player, sys.stdout, stop)
    except KeyboardInterrupt:
        stop.set()
    finally:
        if clock is not None:
            clock.close()
        sender.close()
        bus.close()
        for r in readers:
            r.close()
    damaged = [r for r in readers if r.damage]
    for r in damaged:
        if r.damage != damage_at_open[r.path]:
            warn(f"{r.path}: {r.damage}; played up to there")
    print(f"played {player.sent} messages")
    return 1 if damaged else 0
