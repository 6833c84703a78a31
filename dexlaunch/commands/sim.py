"""`dexlaunch sim run|preview|ground|calibrations`: the simulated world offline."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import TextIO

from dexlaunch.commands._args import fail, number

# s; lockstep drives 80 s in about 1 s, so an hour is about a minute. The same cap as a
# scenario's `duration:` (hal.sim.scenario.MAX_DURATION_S, not imported: --help stays fast).
MAX_DURATION_S = 3600.0

HELP = """\
The simulated world of a scenario (hal.sim; docs/sim.md), without a bus.

  run      drive the route in lockstep: the vehicle-controller core follows breadcrumbs from
           the a priori map (--follow map) or the true road (--follow truth) with the
           scenario's GPS error; writes the run (MCAP, or JSON of poses) and prints its score.
  preview  render the five cameras (and the LIDAR's hits) at a point of the route to a PNG.
  ground   build (and cache) the scenario's ground raster, optionally write a small picture.
  calibrations
           write the simulated cameras' and LIDAR's calibration YAMLs (what the detector nodes
           of a simulated session read; manifests/calib/sim/ holds plumbrook's).
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sim", help="run, preview or prepare a simulated scenario offline",
                       description=HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    s = p.add_subparsers(dest="sim_command", metavar="ACTION")
    r = s.add_parser("run", help="lockstep run of a scenario, scored against ground truth",
                     description="Drive a scenario's route in lockstep and score it (see dexlaunch eval).")
    r.add_argument("scenario", type=Path)
    r.add_argument("--follow", choices=("map", "truth"), default="map",
                   help="breadcrumbs from the a priori map (default) or the true road")
    r.add_argument("-o", "--output", type=Path, required=True, help="run file: .mcap or .json")
    r.add_argument("--duration", type=number(0.0, MAX_DURATION_S, lo_open=True, unit="s"),
                   help=f"s, > 0 and at most {MAX_DURATION_S:g} (default: the scenario's)")
    r.add_argument("--plot", type=Path, help="also write the error plot here (.png, .jpg)")
    r.set_defaults(func=_run)
    v = s.add_parser("preview", help="render the rig at one point of the route",
                     description="Render the five cameras at distance --at along the route into one PNG.")
    v.add_argument("scenario", type=Path)
    v.add_argument("-o", "--output", type=Path, required=True, help="the picture (.png, .jpg)")
    v.add_argument("--at", type=number(), default=20.0,
                   help="m along the route, 0 to the route's length (default 20)")
    v.add_argument("--camera", help="only this camera, full size")
    v.set_defaults(func=_preview)
    g = s.add_parser("ground", help="build and cache the ground raster",
                     description="Build the scenario's ground raster into the cache ($DEXTER_SIM_CACHE).")
    g.add_argument("scenario", type=Path)
    g.add_argument("-o", "--output", type=Path, help="a downscaled picture of it (.png, .jpg)")
    g.set_defaults(func=_ground)
    c = s.add_parser("calibrations", help="write the simulated sensors' calibration files",
                     description="Write one lanegeom calibration YAML per simulated sensor of the "
                                 "scenario's rig (CAMERA.yaml, lidar_road.yaml) into DIR.")
    c.add_argument("scenario", type=Path)
    c.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    c.set_defaults(func=_calibrations)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


class Progress:
    """`sim run`'s progress on stderr, at most every `every_s` s of wall time (a live line on a
    terminal), so a long run is not taken for a hung one; a run shorter than that says nothing."""

    def __init__(self, stream: TextIO = sys.stderr, every_s: float = 3.0) -> None:
        self.stream, self.every_s = stream, every_s
        self._next = time.monotonic() + every_s
        self._shown = False

    def __call__(self, t: float, total: float) -> None:
        now = time.monotonic()
        done = t >= total
        if (done and not self._shown) or (not done and now < self._next):
            return
        self._next, self._shown = now + self.every_s, True
        text = f"sim run: {t:.0f}/{total:.0f} s simulated"
        if self.stream.isatty():
            self.stream.write(f"\r{text}" + ("\n" if done else ""))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


def _outputs_ok(check) -> int | None:  # None if the outputs can be written, else the exit code
    from dexlaunch.commands._outputs import OutputError

    try:
        check()
    except OutputError as exc:
        return fail(str(exc))
    return None


def _load(path: Path, build_world: bool = True):  # -> World (or Scenario), or an int exit code
    from hal.sim.scenario import load_scenario
    from hal.sim.world import World
    from hal.sim.yaml_lines import ScenarioError
    from modules.roadnet import RouteFileError

    if not path.is_file():
        return fail(f"{path}: cannot read: {'is a folder' if path.is_dir() else 'no such file'}")
    try:
        scenario = load_scenario(path)
        return World(scenario) if build_world else scenario
    except ScenarioError as exc:
        # Line 0 means "the whole file" (it could not be read): no line to show.
        return fail(f"{exc.path}: {exc.reason}" if exc.line == 0 else str(exc))
    except RouteFileError as exc:
        return fail(str(exc))
    except (ValueError, KeyError) as exc:
        return fail(f"{path}: {exc}")


def _run(args: argparse.Namespace) -> int:
    import json

    from dexlaunch.commands._outputs import (
        OutputError,
        check_output_file,
        check_output_image,
        check_suffix,
        write_image,
    )

    def check() -> None:
        check_suffix(args.output, "-o", (".mcap", ".json"))
        check_output_file(args.output, "-o")
        if args.plot:
            check_output_image(args.plot, "--plot")

    if (code := _outputs_ok(check)) is not None:
        return code
    world = _load(args.scenario)
    if isinstance(world, int):
        return world

    from hal.sim.evaluate import score_poses
    from hal.sim.plot import plot_score
    from hal.sim.poselog import TRUTH_TOPIC, write_json, write_mcap
    from hal.sim.runner import run_lockstep

    result = run_lockstep(world, args.follow, args.duration, progress=Progress())
    try:  # scored before anything is written: a run that cannot be scored leaves no file
        score = score_poses(world, result.poses)
    except ValueError as exc:
        return fail(f"{args.scenario}: the run cannot be scored: {exc}", 1)
    # Written beside the output and renamed at the end: a failed or interrupted write leaves the
    # previous run file whole (a symlink at -o is replaced, not written through).
    tmp = args.output.with_name(f".{args.output.name}.{os.getpid()}.partial")
    try:
        if args.output.suffix.lower() == ".json":
            write_json(tmp, result.poses)
        else:
            write_mcap(tmp, {TRUTH_TOPIC: result.poses, "dex/vehicle/state": result.states})
        os.replace(tmp, args.output)
    except OSError as exc:
        return fail(f"-o {args.output}: cannot write the run: {exc.strerror or exc}", 1)
    finally:
        tmp.unlink(missing_ok=True)
    if args.plot:
        try:
            write_image(args.plot, plot_score(score, f"{world.scenario.name} follow {args.follow}"), "--plot")
        except OutputError as exc:
            return fail(str(exc))
    print(json.dumps({"run": str(args.output), "follow": args.follow, **score.summary()}))
    return 0


def _preview(args: argparse.Namespace) -> int:
    from dexlaunch.commands._outputs import OutputError, check_output_image, write_image

    if (code := _outputs_ok(lambda: check_output_image(args.output, "-o"))) is not None:
        return code
    world = _load(args.scenario)
    if isinstance(world, int):
        return world
    from hal.sim.ground_cache import GroundCacheError
    from hal.sim.preview import render_preview

    length = world.route.curve.length
    if not 0.0 <= args.at <= length:
        return fail(f"--at {args.at:g}: outside the route of {args.scenario}; give 0 to {length:.1f} m")
    try:
        img = render_preview(world, args.at, args.camera)
    except KeyError as exc:
        return fail(str(exc.args[0]))
    except GroundCacheError as exc:
        return fail(str(exc), 1)
    try:
        write_image(args.output, img, "-o")
    except OutputError as exc:
        return fail(str(exc))
    print(str(args.output))
    return 0


def _ground(args: argparse.Namespace) -> int:
    from dexlaunch.commands._outputs import OutputError, check_output_image, write_image

    if args.output and (code := _outputs_ok(lambda: check_output_image(args.output, "-o"))) is not None:
        return code
    world = _load(args.scenario)
    if isinstance(world, int):
        return world
    import cv2

    from hal.sim.ground_cache import GroundCacheError, cache_dir, cache_key, load_ground

    t0 = time.perf_counter()
    try:
        g = load_ground(world)
    except GroundCacheError as exc:
        return fail(str(exc), 1)
    print(f"{cache_dir() / cache_key(world)}: {g.geometry.width}x{g.geometry.height} cells of "
          f"{g.geometry.res * 100:.1f} cm in {time.perf_counter() - t0:.1f} s")
    if args.output:
        scale = min(1.0, 1600 / g.geometry.width)
        try:
            write_image(args.output, cv2.resize(g.bgr, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA), "-o")
        except OutputError as exc:
            return fail(str(exc))
    return 0


def _calibrations(args: argparse.Namespace) -> int:
    from dexlaunch.commands._outputs import prepare_output_dir
    from hal.sim.rig import rig_calibrations
    from modules.lanegeom.calibration_io import save_calibration

    scenario = _load(args.scenario, build_world=False)
    if isinstance(scenario, int):
        return scenario
    if (code := _outputs_ok(lambda: prepare_output_dir(args.output, "-o"))) is not None:
        return code
    for stem, cal in rig_calibrations(scenario).items():
        path = args.output / f"{stem}.yaml"
        save_calibration(cal, path)
        print(f"{path}: {cal.calibration_id}")
    return 0
