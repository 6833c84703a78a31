"""`dexlaunch log start|stop|merge|info|recover`: batches of logs (thesis 5.1)."""

from __future__ import annotations

import argparse

from dexlaunch.commands._args import non_negative
from dexlaunch.commands._connect import add_bus_args

DESCRIPTION = """\
Batches, as DEXTER's centralized logging had them: `start` and `stop` drive every recorder on
every computer at once over dex/control/log; each writes <out_dir>/<batch>/<computer>.mcap.

  dexlaunch log start --batch curve_test     every recorder starts the batch
  dexlaunch log stop                         every recorder finishes its file
  dexlaunch log merge logs/curve_test -o curve_test.mcap
  dexlaunch log info curve_test.mcap
  dexlaunch log recover logs/curve_test/pc1.mcap   (after a recorder was killed)
"""

MERGE_DESCRIPTION = """\
Merge the .mcap files of one batch folder into one time-ordered file.

FILE must not be one of the batch's files (exit 2). FILE inside the folder is left out of the
inputs when it is an earlier merge's output; an existing FILE is only overwritten with --force.
When the folder holds X.mcap and X.recovered.mcap (from `log recover`), only the recovered copy
is merged. A .mcap file that is not MCAP at all is left out with a warning; a damaged file is
merged up to its damage with a warning; both exit 1.
"""

INFO_DESCRIPTION = """\
Topics, counts, rates, duration, time range and origin of each FILE. Every chunk is
decompressed and its CRC checked (about 0.1 s per 100 MB; --no-check trusts the summary).
A damaged or unindexed file is reported with a warning naming the byte and exits 1.
"""

RECOVER_DESCRIPTION = """\
Write a valid, indexed copy of a damaged log (a killed recorder's file, a cut or corrupted
file) with every chunk that is still whole: at damage it goes on at the next whole chunk whose
CRC checks. Prints the chunks and messages kept and each byte range lost.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("log", help="start/stop batches, merge, info, recover",
                       description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    cmds = p.add_subparsers(dest="log_command", metavar="ACTION")
    p.set_defaults(func=lambda _a: (p.print_help(), 2)[1])

    s = cmds.add_parser("start", help="start a batch on every recorder")
    s.add_argument("--batch", default="", help="batch name (default: the UTC time)")
    s.add_argument("--wait", type=non_negative, default=2.5, metavar="S",
                   help="list the recorders that confirm within S seconds; none: exit 1 (default "
                        "2.5; 0: don't wait)")
    add_bus_args(s)
    s.set_defaults(func=control)
    s = cmds.add_parser("stop", help="stop every recorder")
    s.add_argument("--wait", type=non_negative, default=2.5, metavar="S",
                   help="list the recorders that confirm within S seconds; none: exit 1 (default "
                        "2.5; 0: don't wait)")
    add_bus_args(s)
    s.set_defaults(func=control, batch="")

    s = cmds.add_parser("merge", help="merge one batch into a single time-ordered file",
                        description=MERGE_DESCRIPTION,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("batch_dir", metavar="BATCH_DIR", help="folder of the batch's .mcap files")
    s.add_argument("-o", "--output", required=True, metavar="FILE", help="merged file to write")
    s.add_argument("--force", action="store_true",
                   help="overwrite FILE if it exists (never one of the batch's own files)")
    s.add_argument("--compression", choices=["zstd", "lz4", "none"], default="zstd")
    s.set_defaults(func=merge)

    s = cmds.add_parser("info", help="topics, counts, rates, duration and time range",
                        description=INFO_DESCRIPTION,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("files", nargs="+", metavar="FILE")
    s.add_argument("--no-check", dest="check", action="store_false",
                   help="trust the summary: do not decompress the chunks to check their CRCs")
    s.set_defaults(func=info)

    s = cmds.add_parser("recover", help="make a valid file from one a killed recorder left",
                        description=RECOVER_DESCRIPTION,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("file", metavar="FILE")
    s.add_argument("-o", "--output", metavar="OUT",
                   help="file to write (default: FILE with .recovered.mcap)")
    s.set_defaults(func=recover)


def control(args: argparse.Namespace) -> int:
    import sys
    import threading
    import time

    from dexlaunch.commands._connect import bus_from_args
    from logs.recorder import default_batch
    from topics import codec
    from topics.messages import LogCommand, LogControl, ModuleStatus

    start = args.log_command == "start"
    batch = (args.batch or default_batch()) if start else ""
    msg = LogControl(stamp=time.time_ns(), source="dexlaunch log",
                     command=LogCommand.START if start else LogCommand.STOP, batch=batch)
    # A recorder's status says "batch NAME: ..." while recording and "idle" after a stop.
    confirmed: dict[str, str] = {}
    lock = threading.Lock()

    def on_status(sample) -> None:
        try:
            st = codec.decode(ModuleStatus, sample.payload.to_bytes())
        except codec.DecodeError:
            return
        ok = st.message.startswith(f"batch {batch}:") if start else st.message == "idle"
        if ok:
            with lock:
                confirmed[st.module] = st.computer

    with bus_from_args(args) as bus:
        where = ", ".join(bus.config.connect) or "this session"
        sub = bus.session.declare_subscriber("dex/status/*", on_status)
        pub = bus.publisher("dex/control/log")
        time.sleep(0.3)  # let the session find the recorders before the first put
        for _ in range(5):  # recorders treat a repeat as a no-op, so repeat to reach them all
            pub.put(msg)
            time.sleep(0.1)
        time.sleep(max(0.0, args.wait - 0.5))  # statuses come once a second
        sub.undeclare()
    print(f"asked every recorder to start batch {batch}" if start else
          "asked every recorder to stop")
    if args.wait > 0:
        with lock:
            names = sorted(confirmed)
        if names:
            print(f"{len(names)} recorder(s) confirmed: " + ", ".join(
                f"{n} ({confirmed[n] or '?'})" for n in names))
        else:
            # Nothing heard the command, as far as we can tell: not a success.
            print(f"error: no recorder confirmed within {args.wait:g} s on {where}: is a "
                  "session with a recorder running there (`dexlaunch up`), and is this the "
                  "endpoint of its launcher (--connect)?", file=sys.stderr)
            return 1
    else:
        print(f"(--wait 0: not waiting to hear from the recorders on {where})")
    return 0


def merge(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from dexlaunch.commands._args import fail, warn
    from logs.merge import MergeRefused, merge_batch

    d = Path(args.batch_dir)
    if not d.is_dir():
        return fail(f"{d}: not a folder")
    try:
        res = merge_batch(d, args.output, args.compression, force=args.force)
    except MergeRefused as exc:
        return fail(str(exc))
    except OSError as exc:
        return fail(str(exc), 1)
    for note in res.notes:
        print(f"note: {note}", file=sys.stderr)
    for path in res.skipped:
        warn(f"{path}; left out of the merge")
    for dmg in res.damage:
        warn(f"{dmg}; merged what was readable")
    print(f"merged {res.messages} messages from {len(res.files)} files into {res.out}")
    return 1 if res.damage or res.skipped else 0


def info(args: argparse.Namespace) -> int:
    from dexlaunch.commands._args import fail, warn
    from logs.info import format_info, log_info
    from logs.reader import LogOpenError

    code = 0
    for path in args.files:
        try:
            i = log_info(path, check=args.check)
        except LogOpenError as exc:
            code = max(code, fail(str(exc)))
            continue
        print(format_info(i))
        if i.damage:
            how = ("the counts are the summary's, damaged chunks included; `dexlaunch log "
                   "recover` keeps the intact ones") if i.indexed else "counted up to there"
            warn(f"{path}: {i.damage}; {how}")
            code = max(code, 1)
    return code


def recover(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dexlaunch.commands._args import fail
    from logs.reader import LogOpenError
    from logs.recover import recover

    out = args.output or str(Path(args.file).with_suffix(".recovered.mcap"))
    try:
        res = recover(args.file, out)
    except (LogOpenError, ValueError, OSError) as exc:
        return fail(str(exc), 2 if isinstance(exc, (LogOpenError, ValueError)) else 1)
    of = f" of the {res.indexed_chunks} in its index" if res.indexed_chunks is not None else ""
    print(f"recovered {res.messages} messages in {res.chunks} complete chunks{of} into {res.out}")
    for a, b, why in res.lost:
        print(f"  lost bytes {a}-{b} of the input ({b - a} bytes): {why}")
    if res.damage and not res.lost:
        print(f"  the input {res.damage}")
    if res.orphans:
        print(f"  {res.orphans} messages left out: their channel was defined in a lost chunk")
    return 0
