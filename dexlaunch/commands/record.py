"""`dexlaunch record`: record the session's topics to MCAP (thesis 5.1, centralized logging)."""

from __future__ import annotations

import argparse

from dexlaunch.commands._args import non_negative, positive
from dexlaunch.commands._connect import add_bus_args

DESCRIPTION = """\
Record every topic of the session (or a selection) into one MCAP file, chunked, compressed and
indexed, until Ctrl-C, SIGTERM or --duration. A live line shows messages/s, MB/s and drops.
The same recorder runs as a module (`logs.recorder:Recorder`) when a manifest places one on
each computer; then `dexlaunch log start|stop` drives those recorders at once (not this one:
it records its own file until it is stopped).

Exit code: 0 when messages of the session were recorded; 1 when nothing but this recorder's
own status was (no session reached, or no topic matched) or writing failed; 2 for bad options,
or an -o file that exists already (a recording never replaces a file).

Globs are Zenoh key expressions: `*` is one level, `**` any number (dex/camera/*/frame).
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("record", help="record topics to an MCAP file", description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", metavar="PATH",
                   help="file to write; it must not exist (default: rec-<UTC time>.mcap, or "
                        "rec-<UTC time>-2.mcap ... when that is taken); splits add _001, _002 ...")
    p.add_argument("--topics", nargs="+", default=[], metavar="GLOB",
                   help="record only these topics (default: all)")
    p.add_argument("--exclude", nargs="+", default=[], metavar="GLOB",
                   help="never record these topics")
    p.add_argument("--split-size", type=non_negative, default=0.0, metavar="MB",
                   help="start a new file past this many MB (default: never)")
    p.add_argument("--split-duration", type=non_negative, default=0.0, metavar="S",
                   help="start a new file every S seconds (default: never)")
    p.add_argument("--compression", choices=["zstd", "lz4", "none"], default="zstd",
                   help="chunk compression (default: zstd, see docs/logs.md)")
    p.add_argument("--chunk-size", type=positive, default=4.0, metavar="MB",
                   help="MCAP chunk size; a killed recorder loses at most one chunk (default: 4)")
    p.add_argument("--computer", default="", help="computer name stored in the file")
    p.add_argument("--manifest", default="", help="manifest file to store in the metadata")
    p.add_argument("--duration", type=positive, default=None, metavar="S",
                   help="stop after S seconds")
    add_bus_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import asyncio
    import os
    import sys
    import time

    from dexlaunch.commands._args import fail
    from dexlaunch.commands._connect import bus_from_args
    from logs.recorder import Recorder, RecorderParams, default_batch

    if args.output and os.path.lexists(args.output):
        return fail(f"{args.output} exists already: choose another -o, or move that file away "
                    "(a recording never replaces a file)")
    batch = default_batch()
    path = args.output or f"rec-{batch}.mcap"
    params = RecorderParams(
        topics=args.topics, exclude=args.exclude, split_size_mb=args.split_size,
        split_duration_s=args.split_duration, compression=args.compression,
        chunk_size_mb=args.chunk_size, computer=args.computer, autostart=True, batch=batch,
        path=path, manifest=args.manifest, follow_batches=False,
        # -o names a file the user wants: never replace one. The default name is only a time,
        # which two recorders started in the same second share: take the next free one.
        on_exists="refuse" if args.output else "next")
    bus = bus_from_args(args)
    rec = Recorder(f"record-{os.getpid()}", params, bus, computer=args.computer)
    tty = sys.stdout.isatty()

    own = f"dex/status/{rec.name}"
    where = ", ".join(bus.config.connect) or "this session"

    def of_session(r) -> int:
        """Messages recorded from the session (not this recorder's own status)."""
        counts = dict(r.stats.topics)  # a copy: the writer thread adds topics meanwhile
        return sum(n for k, n in counts.items() if k != own)

    async def live() -> None:
        t_end = None if args.duration is None else time.monotonic() + args.duration
        last_t, last_n, last_b = time.monotonic(), 0, 0
        hint_at = time.monotonic() + 3.0  # a session sends statuses at 1 Hz at least
        while rec.recording is None and not rec.last_error:
            await asyncio.sleep(0.02)
        while True:
            await asyncio.sleep(1.0)
            r = rec.recording
            if r is None or r.error or rec.last_error:
                break
            now, s = time.monotonic(), r.stats
            dt = now - last_t
            line = (f"{s.files[-1]}: {(s.written - last_n) / dt:7.1f} msg/s "
                    f"{(s.bytes_in - last_b) / dt / 1e6:7.2f} MB/s  {s.written} msgs  "
                    f"{s.dropped} dropped")
            last_t, last_n, last_b = now, s.written, s.bytes_in
            print(("\r" + line + "\x1b[K") if tty else line, end="" if tty else "\n", flush=True)
            if hint_at and now >= hint_at:
                hint_at = 0.0
                if not of_session(r):
                    print(("\n" if tty else "") + f"warning: nothing from the session yet on "
                          f"{where}: is `dexlaunch up` running there (--connect)?",
                          file=sys.stderr, flush=True)
            if t_end is not None and now >= t_end:
                break
        rec.request_stop()

    async def main() -> None:
        task = asyncio.ensure_future(live())
        await rec.run()
        task.cancel()

    try:
        asyncio.run(main())
    finally:
        bus.close()
    if tty:
        print()
    if rec.last_error:
        return fail(rec.last_error, 1)
    for r in rec.done:
        s = r.stats
        print(f"recorded {s.written} messages ({s.bytes_in / 1e6:.1f} MB) to "
              f"{', '.join(r.stats.files)}; {s.dropped} dropped, {s.malformed} malformed")
    if not any(of_session(r) for r in rec.done):
        return fail(f"no message of the session was recorded (only this recorder's own "
                    f"status) on {where}: is `dexlaunch up` running there (--connect), and "
                    "do --topics/--exclude match anything?", 1)
    return 0
