"""`dexlaunch rndf info|draw`: inspect a DARPA RNDF (or an MDF over its RNDF) and draw its map."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import TextIO

from dexlaunch.commands._args import number

MIN_WIDTH, MAX_WIDTH = 200, 20000  # px; the picture is up to twice as tall: 20000 is 2.4 GB of BGR

INFO_HELP = """\
Print what a route file holds. For an RNDF: the counts of segments, zones, lanes, waypoints,
exits (lane and zone exits), checkpoints, stops and parking spots, and any warnings. For an MDF
(.mdf, give its RNDF with --rndf to cross-check it): the checkpoint sequence and speed limits.
Exit code 2 and every error as FILE:LINE: reason if the file is invalid.
"""

DRAW_HELP = """\
Draw an RNDF's network to a PNG: lanes (grey band = lane width) with their centrelines, waypoints,
exits (orange arrows), stops (red), checkpoints (green, labelled), zones and a scale bar.
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("rndf", help="inspect and draw DARPA RNDF/MDF route files",
                                   description="Inspect and draw DARPA RNDF/MDF route files.")
    sub = parser.add_subparsers(dest="rndf_command", metavar="ACTION")
    info = sub.add_parser("info", help="counts of an RNDF, or checkpoints and speeds of an MDF",
                          description=INFO_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    info.add_argument("file", type=Path, help="an .rndf file, or an .mdf file")
    info.add_argument("--rndf", type=Path, help="for an MDF: the RNDF it refers to (cross-checks it)")
    info.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    info.set_defaults(func=_info)
    draw = sub.add_parser("draw", help="draw an RNDF to a PNG", description=DRAW_HELP,
                          formatter_class=argparse.RawDescriptionHelpFormatter)
    draw.add_argument("file", type=Path, help="an .rndf file")
    draw.add_argument("-o", "--output", type=Path, required=True, help="PNG file to write")
    draw.add_argument("--width", type=number(MIN_WIDTH, MAX_WIDTH, integer=True, unit="px"), default=1600,
                      help=f"image width in pixels, {MIN_WIDTH} to {MAX_WIDTH} (default 1600)")
    draw.add_argument("--no-labels", action="store_true", help="leave out lane and checkpoint labels")
    draw.set_defaults(func=_draw)
    parser.set_defaults(func=lambda args: (parser.print_help(), 2)[1])


def _is_mdf(path: Path) -> bool:
    if path.suffix.lower() == ".mdf":
        return True
    try:
        with path.open("rb") as f:
            return f.read(64).removeprefix(b"\xef\xbb\xbf").lstrip().startswith(b"MDF_name")
    except OSError:
        return False


def _fail(message: str) -> int:
    print(message, file=sys.stderr)
    return 2


class Progress:
    """Prints `FILE: 45% read (4 s)` on stderr while a big RNDF is parsed: a 33 MB file takes
    seconds, and silence looks like a hang. Quiet for a parse shorter than `after` seconds,
    then one line every `every` seconds."""

    def __init__(self, path: Path, stream: TextIO | None = None, after: float = 2.0, every: float = 2.0) -> None:
        self.path, self.stream, self.after, self.every = path, stream, after, every
        self.start = time.monotonic()
        self.shown = -float("inf")  # when the last line was printed

    def __call__(self, fraction: float) -> None:
        now = time.monotonic()
        if now - self.start >= self.after and now - self.shown >= self.every:
            self.shown = now
            print(f"{self.path}: {fraction:.0%} read ({now - self.start:.0f} s)",
                  file=self.stream or sys.stderr, flush=True)


def _load(path: Path, progress: Progress | None = None):  # -> Rndf, or an int exit code
    from modules.roadnet import RouteFileError, load_rndf

    try:
        return load_rndf(path, progress or Progress(path))
    except OSError as exc:
        return _fail(f"{path}: cannot read: {exc.strerror or exc}")
    except RouteFileError as exc:
        return _fail(f"{path}: {len(exc.errors)} error(s)\n{exc.report()}")


def _info(args: argparse.Namespace) -> int:
    if _is_mdf(args.file):
        return _info_mdf(args)
    rndf = _load(args.file)
    if isinstance(rndf, int):
        return rndf
    counts = rndf.counts()
    if args.json:
        print(json.dumps({"file": str(args.file), "name": rndf.name, "format_version": rndf.format_version,
                          **counts, "warnings": [str(w) for w in rndf.warnings]}))
        return 0
    print(f"{args.file}: RNDF {rndf.name} (format {rndf.format_version or '?'}, {rndf.creation_date or 'undated'})")
    for key, value in counts.items():
        print(f"  {key:12s} {value}")
    for w in rndf.warnings:
        print(f"warning: {w}", file=sys.stderr)
    return 0


def _info_mdf(args: argparse.Namespace) -> int:
    from modules.roadnet import RouteFileError, check_mdf_against, load_mdf

    try:
        mdf = load_mdf(args.file)
    except OSError as exc:
        return _fail(f"{args.file}: cannot read: {exc.strerror or exc}")
    except RouteFileError as exc:
        return _fail(f"{args.file}: {len(exc.errors)} error(s)\n{exc.report()}")
    route: list[str] = []
    if args.rndf is not None:
        rndf = _load(args.rndf)
        if isinstance(rndf, int):
            return rndf
        try:
            check_mdf_against(mdf, rndf)
        except RouteFileError as exc:
            return _fail(f"{args.file}: {len(exc.errors)} error(s) against {args.rndf}\n{exc.report()}")
        where = rndf.checkpoint_waypoints()
        route = [str(where[n]) for n in mdf.checkpoints]
    limits = [{"id": s.id, "min_mph": s.min_mph, "max_mph": s.max_mph, "max_mps": round(s.max_mps, 3)}
              for s in mdf.speed_limits]
    if args.json:
        print(json.dumps({"file": str(args.file), "name": mdf.name, "rndf": mdf.rndf_name,
                          "checkpoints": mdf.checkpoints, "checkpoint_waypoints": route,
                          "speed_limits": limits, "warnings": [str(w) for w in mdf.warnings]}))
        return 0
    print(f"{args.file}: MDF {mdf.name} for RNDF {mdf.rndf_name}")
    print(f"  checkpoints  {len(mdf.checkpoints)}: " + " -> ".join(
        f"{n}" + (f" ({route[i]})" if route else "") for i, n in enumerate(mdf.checkpoints)))
    print(f"  speed limits {len(limits)}:")
    for s in mdf.speed_limits:
        print(f"    {s.id:4d}  {s.min_mph:g}-{s.max_mph:g} mph ({s.min_mps:.1f}-{s.max_mps:.1f} m/s)")
    for w in mdf.warnings:
        print(f"warning: {w}", file=sys.stderr)
    return 0


def _draw(args: argparse.Namespace) -> int:
    from dexlaunch.commands._outputs import OutputError, check_output_file, write_image

    if args.output.suffix.lower() != ".png":
        return _fail(f"-o {args.output}: the output must be a .png file")
    try:
        check_output_file(args.output, "-o")
    except OutputError as exc:
        return _fail(str(exc))
    rndf = _load(args.file)
    if isinstance(rndf, int):
        return rndf
    from modules.roadnet import RoadGraph, RouteFileError
    from modules.roadnet.draw import draw_graph

    try:
        graph = RoadGraph(rndf)  # refuses a course too wide for a plane map
    except RouteFileError as exc:
        return _fail(f"{args.file}: {len(exc.errors)} error(s)\n{exc.report()}")
    img = draw_graph(graph, width=args.width, labels=not args.no_labels)
    try:
        write_image(args.output, img, "-o")
    except OutputError as exc:  # the path was checked: this is a failure (disk full...), not bad input
        print(exc, file=sys.stderr)
        return 1
    print(f"wrote {args.output} ({img.shape[1]}x{img.shape[0]})")
    return 0
