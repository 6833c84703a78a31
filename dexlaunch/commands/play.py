"""`dexlaunch play`: republish logs with their timing, and a scroll bar (thesis 5.1 playback)."""

from __future__ import annotations

import argparse

from dexlaunch.commands._args import non_negative, parse_seconds, positive
from dexlaunch.commands._connect import add_bus_args

DESCRIPTION = """\
Republish one or more logs (e.g. the files of one batch) with their original relative timing,
and publish the log time on dex/clock so modules run on it.

In a terminal the scroll bar takes keys:
  space pause/resume   <-/-> seek 1 s   shift+<-/-> 10 s   up/down rate x2 / /2
  .  step one message  type a time (12.5, 1:02) then Enter to jump there   q quit
When stdout is not a terminal it prints one progress line a second (and --paused, which needs
the keys, is refused). Files with no messages are left out, with a warning.

Develop a module against a log: --exclude its recorded outputs and run the module live; it
recomputes them from the played inputs.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("play", help="play logs back onto the bus", description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("files", nargs="+", metavar="FILE", help=".mcap files, played as one")
    p.add_argument("--rate", type=positive, default=1.0,
                   help="speed factor, a finite number > 0 (default: 1)")
    p.add_argument("--start", type=parse_seconds, default=0.0, metavar="T",
                   help="start T seconds into the log (s, m:ss or h:mm:ss)")
    p.add_argument("--end", type=parse_seconds, default=None, metavar="T",
                   help="stop T seconds into the log")
    p.add_argument("--loop", action="store_true",
                   help="at the end (or --end) start again at --start")
    p.add_argument("--topics", nargs="+", default=[], metavar="GLOB", help="play only these")
    p.add_argument("--exclude", nargs="+", default=[], metavar="GLOB",
                   help="leave these out (e.g. a module's outputs, to recompute them live)")
    p.add_argument("--paused", action="store_true",
                   help="start paused (needs a terminal: space resumes)")
    p.add_argument("--clock", action=argparse.BooleanOptionalAction, default=True,
                   help="publish the log time on dex/clock (default: on)")
    p.add_argument("--with-status", action="store_true",
                   help="also play the recorded dex/status/* (off: they would look like live modules)")
    p.add_argument("--delay", type=non_negative, default=0.5, metavar="S",
                   help="wait S seconds after joining the bus, so subscribers are found (default: 0.5)")
    add_bus_args(p)
    p.set_defaults(func=run, parser=p)


def _brief(names: list[str], most: int = 8) -> str:
    """At most `most` names, then how many more."""
    more = len(names) - most
    return ", ".join(names[:most]) + (f" (+{more} more)" if more > 0 else "")


def run(args: argparse.Namespace) -> int:
    import signal
    import sys
    import threading
    import time

    from dexlaunch.commands._args import fail, warn
    from dexlaunch.commands._connect import bus_from_args
    from logs.player import Player, PlayOptions
    from logs.reader import LogOpenError, LogReader
    from logs.select import TopicFilter, unlogged_topics
    from logs.sender import BusSender, ClockThread
    from logs.tui import fmt_time, run_plain, run_tty, terminal_width

    parser: argparse.ArgumentParser = args.parser
    if args.paused and not (sys.stdin.isatty() and sys.stdout.isatty()):
        # Keys are read only in a terminal: paused playback could never be resumed.
        parser.error("--paused needs a terminal (stdin and stdout): keys resume playback, and "
                     "they are read only in a terminal; leave out --paused")
    readers: list[LogReader] = []
    try:
        for path in args.files:
            readers.append(LogReader(path))
    except LogOpenError as exc:
        for r in readers:
            r.close()
        return fail(str(exc))

    def close_readers() -> None:
        for r in readers:
            r.close()

    damage_at_open = {r.path: r.damage for r in readers}

    def warn_new_damage(done: str) -> None:
        for r in readers:
            if r.damage and r.damage != damage_at_open[r.path]:
                warn(f"{r.path}: {r.damage}; {done} up to there")

    # A file with no message (a recorder killed before its first chunk, a recovered empty
    # file) has no place on the timeline: counting it would start the log at time 0.
    playable = [r for r in readers if r.contents.chunks]
    if not playable:
        close_readers()
        return fail(f"no messages in {', '.join(args.files)}", 1)
    for r in readers:
        if not r.contents.chunks:
            warn(f"{r.path}: no messages{f'; {r.damage}' if r.damage else ''}; left out")
        elif r.damage:
            warn(f"{r.path}: {r.damage}; playing up to there")
    t0 = min(r.start_time for r in playable)
    dur_ns = max(r.end_time for r in playable) - t0
    start_ns = int(args.start * 1e9)
    end_ns = None if args.end is None else int(args.end * 1e9)
    length = f"the log is {fmt_time(dur_ns / 1e9)} long ({dur_ns / 1e9:g} s)"
    if end_ns is not None and end_ns <= start_ns:
        close_readers()
        parser.error(f"--start {args.start:g} --end {args.end:g}: an empty time range (--end must "
                     f"be after --start); {length}")
    if start_ns > dur_ns:
        close_readers()
        parser.error(f"--start {args.start:g} is after the end of the log; {length}")
    exclude = [*args.exclude, *unlogged_topics(), *([] if args.with_status else ["dex/status/**"])]
    keep = TopicFilter(args.topics, exclude)
    if (why := _nothing_selected(playable, keep, args, t0 + start_ns,
                                 None if end_ns is None else t0 + end_ns)) is not None:
        warn_new_damage("read")
        close_readers()
        return fail(why, 1)
    opts = PlayOptions(rate=args.rate, start_s=args.start, end_s=args.end, loop=args.loop,
                       paused=args.paused)
    bus = bus_from_args(args)
    sender = BusSender(bus.session)
    player = Player(playable, sender.send, keep, opts, prepare=sender.prepare)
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
    warn_new_damage("played")
    damaged = [r for r in readers if r.damage]
    print(f"played {player.sent} messages")
    if player.sent and not sender.reached:
        where = ", ".join(bus.config.connect or bus.config.listen)
        warn(f"no subscriber of the played topics was reached on {where}: the messages went "
             "to nobody (is the stack running there? --connect)")
    return 1 if damaged else 0


def _nothing_selected(readers: list, keep, args: argparse.Namespace, start: int,
                      end: int | None) -> str | None:
    """Why the topic filters and the time range select no message, or None if they select one.
    Looking costs what the start of playback costs: the chunks up to the first kept message."""
    from logs.reader import merged
    from logs.tui import fmt_time

    files = ", ".join(r.path for r in readers)
    have = sorted({t for r in readers for t in r.topics()})
    wanted = [t for t in have if keep(t)]
    if not wanted:
        said = [*(["--topics " + " ".join(args.topics)] if args.topics else []),
                *(["--exclude " + " ".join(args.exclude)] if args.exclude else [])]
        if not args.with_status and any(t.startswith("dex/status/") for t in have):
            said.append("dex/status/** left out without --with-status")
        what = "; ".join(said) or "the topics played"
        return f"no topic of {files} matches {what}; it has: {_brief(have) or 'no topics'}"
    it = merged(readers, start, end, keep)
    if next(it, None) is not None:
        return None
    t0 = min(r.start_time for r in readers)
    span = f"{fmt_time((start - t0) / 1e9)} to " + (
        "the end" if end is None else fmt_time((end - t0) / 1e9))
    return f"no message of {_brief(wanted)} from {span} in {files}"
