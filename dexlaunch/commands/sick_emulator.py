"""`dexlaunch sick-emulator`: a software SICK LMS291-S14 on a pseudo-terminal."""

from __future__ import annotations

import argparse
import sys

from dexlaunch.commands._args import count, non_negative, number

HELP = """\
Emulate a SICK LMS291-S14 road LIDAR on a pseudo-terminal (thesis 4.3).

Creates a pty and a symlink at --link, so any LMS2xx driver can open that path as its serial
port. The emulated device speaks the LMS2xx telegram protocol: power-up at 9600 Bd, baud
changes, installation mode with the password SICK_LMS, a configuration kept while the emulator
runs, status/type/configuration replies and the 20h 50h range + reflectivity stream, paced at
the modelled line rate. Stop it with Ctrl-C or SIGTERM; the symlink is removed.

examples:
  dexlaunch sick-emulator --link /tmp/lms
  dexlaunch sick-emulator --link /tmp/lms --faults crc=0.01,truncate=0.01,garbage=0.05
  dexlaunch sick-emulator --link /tmp/lms --scene scans.npz --baud 500000
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("sick-emulator", help="emulate the SICK LMS291-S14 on a pty",
                              description=HELP,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--link", required=True, metavar="PATH",
                   help="symlink to create for the pty (a driver opens this path)")
    p.add_argument("--baud", type=int, default=9600, choices=(9600, 19200, 38400, 500000),
                   help="the device's rate at start (default 9600, the power-on rate)")
    p.add_argument("--scene", default="road", metavar="road|FILE.npz",
                   help="'road' (flat road, curbs, two painted lines) or an .npz file with "
                        "arrays ranges (N,181) in metres and reflectivity (N,181)")
    p.add_argument("--height", type=number(0.0, lo_open=True, unit="m"), default=1.9, metavar="M",
                   help="road scene: scanner height above the road (default 1.9 m)")
    p.add_argument("--pitch", type=number(0.0, 90.0, lo_open=True, unit="deg"), default=15.2, metavar="DEG",
                   help="road scene: downward pitch (default 15.2 deg, road met ~7 m ahead)")
    p.add_argument("--faults", default="", metavar="SPEC",
                   help="faults, e.g. crc=0.01,truncate=0.01,garbage=0.05,drop=0.01 "
                        "(probabilities per scan) and request_crc=0.1 (requests NAKed)")
    p.add_argument("--seed", type=count, default=0, help="random seed for faults and noise")
    p.add_argument("--mode-change-s", type=non_negative, default=0.03, metavar="S",
                   help="time the device takes to switch modes (listing: up to 3 s)")
    p.set_defaults(func=run)


def link_problem(link: str) -> str | None:
    """What is wrong with --link before a pty is made (PtyLink refuses a regular file there
    too: it must never replace one)."""
    from pathlib import Path

    if not link.strip():
        return "--link is empty; give the path of the symlink to create, e.g. /tmp/lms"
    path = Path(link)
    if link.endswith("/") or not path.name:
        return f"--link {link!r}: give a file path for the symlink, not a folder"
    if path.is_dir() and not path.is_symlink():
        return f"--link {link!r}: is a folder; give a path for the symlink inside it"
    if path.exists() and not path.is_symlink():
        return f"--link {link!r}: a file that is not a symlink is there; it is not replaced"
    folder = path.parent
    if not folder.exists():
        return f"--link {link!r}: the folder {str(folder)!r} does not exist"
    if not folder.is_dir():
        return f"--link {link!r}: {str(folder)!r} is not a folder"
    return None


def run(args: argparse.Namespace) -> int:
    import signal
    import threading
    from dataclasses import replace
    from pathlib import Path

    from hal.sick.emulator.device import LmsDevice, Timing
    from hal.sick.emulator.faults import Faults, FaultSpecError
    from hal.sick.emulator.pty_link import LinkError
    from hal.sick.emulator.runner import Emulator
    from hal.sick.emulator.scene import RecordedScans, RoadScene, ScanSource

    bad = link_problem(args.link)
    if bad:
        print(f"sick-emulator: {bad}", file=sys.stderr)
        return 2
    try:
        faults = Faults.parse(args.faults)
    except FaultSpecError as exc:
        print(f"sick-emulator: --faults: {exc}", file=sys.stderr)
        return 2
    source: ScanSource
    if args.scene == "road":
        source = RoadScene(height_m=args.height, pitch_deg=args.pitch, seed=args.seed)
    else:
        try:
            source = RecordedScans(Path(args.scene))
        except ValueError as exc:
            print(f"sick-emulator: --scene: {exc}", file=sys.stderr)
            return 2
    device = LmsDevice(baud=args.baud,
                       timing=replace(Timing(), mode_change_s=args.mode_change_s))
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    emulator = Emulator(args.link, device=device, source=source, faults=faults, seed=args.seed)
    print(f"sick-emulator: LMS291-S14 at {args.baud} Bd on {args.link}", file=sys.stderr,
          flush=True)
    try:
        emulator.run(stop)
    except (LinkError, OSError) as exc:
        print(f"sick-emulator: {args.link}: {exc}", file=sys.stderr)
        return 1
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    s = emulator.stats
    print(f"sick-emulator: stopped; {s.requests} requests, {s.scans_sent} scans sent, "
          f"{device.eeprom_writes} EEPROM writes", file=sys.stderr)
    return 0
