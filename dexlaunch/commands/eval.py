"""`dexlaunch eval LOG --scenario S`: score a run against the simulator's ground truth."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from dexlaunch.commands._args import fail, number

HELP = """\
Score a simulated run from its ground truth (thesis 10.4, Figure 28): the lateral error of the
driven path (dex/truth/pose) against the true lane centre of the scenario's route, in lane
widths over time, and the share of time inside the lane (|error| < half a lane minus half
DEXTER's 2 m width).

LOG is an MCAP file recorded by the logs module (or written by `dexlaunch sim run`), or a JSON
list of TruePose objects. Prints one JSON object (the scorecard); writes a PNG plot like
Figure 28 (default LOG with .eval.png) and the JSON (default LOG with .eval.json).
When the log holds detector reports (dex/detect/*/lines, as the recorder of
manifests/sim_detectors.yaml keeps them), each detector is scored against the truth at its
capture pose too, under "detectors", with a DETECTOR line each (as the live scorecard).
Exit code 2 for a bad scenario or log (not MCAP, no poses, a folder, a pose that is not
finite, a run of another route: its poses a median of more than 50 m from the scenario's
route) and for a bad output (one of the inputs, the other output, a folder, a folder that does
not exist, an image suffix OpenCV cannot write), all before scoring; exit 1 if an output
cannot be written. A damaged or truncated MCAP file (a killed recorder's, a bad chunk) is
scored up to the damage, with a warning naming the file and byte offset, and exits 1.

example:
  dexlaunch sim run scenarios/plumbrook.yaml --follow map -o /tmp/run.mcap
  dexlaunch eval /tmp/run.mcap --scenario scenarios/plumbrook.yaml
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("eval", help="score a simulated run against ground truth (JSON + PNG plot)",
                       description=HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", type=Path, help="an .mcap log with dex/truth/pose, or a .json list of poses")
    p.add_argument("--scenario", type=Path, required=True, help="the scenario YAML the run used")
    p.add_argument("--plot", type=Path, help="PNG to write (default LOG.eval.png)")
    p.add_argument("--json", type=Path, dest="json_out", help="JSON to write (default LOG.eval.json)")
    p.add_argument("--vehicle-width", type=number(0.0, lo_open=True, unit="m"), default=2.0, help="m (default 2.0, DEXTER)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json

    from dexlaunch.commands._outputs import OutputError, write_image
    from hal.sim.evaluate import OFF_ROUTE_M, median_route_distance, score_poses
    from hal.sim.plot import plot_score
    from hal.sim.poselog import LogError, read_true_poses
    from hal.sim.scenario import load_scenario
    from hal.sim.world import World
    from hal.sim.yaml_lines import ScenarioError
    from modules.roadnet import RouteFileError

    damage: list[str] = []
    try:
        world = World(load_scenario(args.scenario))
        poses = read_true_poses(args.log, damage=damage)
    except ScenarioError as exc:
        # Line 0 means the whole file (it could not be read): no line to show.
        return fail(f"{exc.path}: {exc.reason}" if exc.line == 0 else str(exc))
    except (RouteFileError, LogError) as exc:
        return fail(str(exc))
    except ValueError as exc:  # a route that does not fit the RNDF
        return fail(f"{args.scenario}: {exc}")
    plot = args.plot or args.log.with_suffix(".eval.png")
    out = args.json_out or args.log.with_suffix(".eval.json")
    try:
        _check_outputs(args, plot, out)
    except OutputError as exc:
        return fail(str(exc))
    if (off := median_route_distance(world, poses)) > OFF_ROUTE_M:  # its scores would be noise
        return fail(f"{args.log}: the run does not belong to the route of {args.scenario}: its poses are "
                    f"a median {off:.0f} m from it (more than {OFF_ROUTE_M:g} m)")
    score = score_poses(world, poses, args.vehicle_width)
    card = {"log": str(args.log), "scenario": str(args.scenario), **score.summary(), "plot": str(plot)}
    lines = _detector_lines(world, poses, args.log, card, damage)
    if damage:
        card["damage"] = list(dict.fromkeys(damage))
    try:
        write_image(plot, plot_score(score, world.scenario.name), "--plot")
    except OutputError as exc:
        return fail(str(exc), 1)
    try:  # allow_nan=False: the poses are finite, and a NaN would make the file invalid JSON
        out.write_text(json.dumps({**card, "t": score.t.round(3).tolist(),
                                   "error_lanes": score.error_lanes.round(4).tolist()}, allow_nan=False))
    except OSError as exc:
        return fail(f"--json {out}: cannot write: {exc.strerror or exc}", 1)
    print(json.dumps(card, allow_nan=False))
    if lines:
        print("\n".join(lines))
    for d in dict.fromkeys(damage):  # the same damage may stop both reads
        print(f"warning: {args.log}: {d}; scored what was readable before it", file=sys.stderr)
    return 1 if damage else 0


def _check_outputs(args: argparse.Namespace, plot: Path, out: Path) -> None:
    """OutputError for an output that would overwrite an input or the other output, or that
    cannot be written; checked before the scoring, so a bad name leaves no file behind."""
    from dexlaunch.commands._outputs import OutputError, check_output_file, check_output_image

    for option, path in (("--plot", plot), ("--json", out)):
        for what, given in (("the run", args.log), ("the scenario", args.scenario)):
            if _same_file(path, given):
                raise OutputError(f"{option} {path}: is an input ({what} {given}); give another name")
    if _same_file(plot, out):
        raise OutputError(f"--plot {plot} and --json {out}: the same file; give two names")
    check_output_image(plot, "--plot")
    check_output_file(out, "--json")


def _same_file(a: Path, b: Path) -> bool:
    """One file by any path (a link, `..`): samefile where both exist, else the resolved paths."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return a.resolve() == b.resolve()


def _detector_lines(world, poses, log: Path, card: dict, damage: list[str]) -> list[str]:
    """Score the log's detector reports (if any) into card["detectors"]; their text lines."""
    from hal.sim.detector_score import LiveScores, scores_text
    from hal.sim.ground_cache import load_ground
    from hal.sim.poselog import read_line_reports

    reports = read_line_reports(log, damage)
    if not reports:
        return []
    scores = LiveScores(world, load_ground(world), sorted(poses, key=lambda p: p.stamp))
    for r in reports:
        scores.report(r)
    card["detectors"] = scores.summary()
    return scores_text(card["detectors"])
