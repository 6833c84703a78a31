"""`dexlaunch sim run|preview|ground|calibrations`: the simulated world offline."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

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
    r.add_argument("--duration", type=float, help="s (default: the scenario's)")
    r.add_argument("--plot", type=Path, help="also write the error plot PNG here")
    r.set_defaults(func=_run)
    v = s.add_parser("preview", help="render the rig at one point of the route",
                     description="Render the five cameras at distance --at along the route into one PNG.")
    v.add_argument("scenario", type=Path)
    v.add_argument("-o", "--output", type=Path, required=True)
    v.add_argument("--at", type=float, default=20.0, help="m along the route (default 20)")
    v.add_argument("--camera", help="only this camera, full size")
    v.set_defaults(func=_preview)
    g = s.add_parser("ground", help="build and cache the ground raster",
                     description="Build the scenario's ground raster into the cache ($DEXTER_SIM_CACHE).")
    g.add_argument("scenario", type=Path)
    g.add_argument("-o", "--output", type=Path, help="a downscaled picture of it")
    g.set_defaults(func=_ground)
    c = s.add_parser("calibrations", help="write the simulated sensors' calibration files",
                     description="Write one lanegeom calibration YAML per simulated sensor of the "
                                 "scenario's rig (CAMERA.yaml, lidar_road.yaml) into DIR.")
    c.add_argument("scenario", type=Path)
    c.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    c.set_defaults(func=_calibrations)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _world(path: Path):  # -> World, or an int exit code
    from hal.sim.scenario import load_scenario
    from hal.sim.world import World
    from hal.sim.yaml_lines import ScenarioError
    from modules.roadnet import RouteFileError

    try:
        return World(load_scenario(path))
    except (ScenarioError, RouteFileError) as exc:
        print(f"error: {exc}", file=sys.stderr)
    except (ValueError, KeyError) as exc:
        print(f"error: {path}: {exc}", file=sys.stderr)
    return 2


def _run(args: argparse.Namespace) -> int:
    import json

    world = _world(args.scenario)
    if isinstance(world, int):
        return world
    import cv2

    from hal.sim.evaluate import score_poses
    from hal.sim.plot import plot_score
    from hal.sim.poselog import TRUTH_TOPIC, write_json, write_mcap
    from hal.sim.runner import run_lockstep

    result = run_lockstep(world, args.follow, args.duration)
    if args.output.suffix.lower() == ".json":
        write_json(args.output, result.poses)
    else:
        write_mcap(args.output, {TRUTH_TOPIC: result.poses, "dex/vehicle/state": result.states})
    score = score_poses(world, result.poses)
    if args.plot:
        cv2.imwrite(str(args.plot), plot_score(score, f"{world.scenario.name} follow {args.follow}"))
    print(json.dumps({"run": str(args.output), "follow": args.follow, **score.summary()}))
    return 0


def _preview(args: argparse.Namespace) -> int:
    world = _world(args.scenario)
    if isinstance(world, int):
        return world
    import cv2

    from hal.sim.preview import render_preview

    try:
        img = render_preview(world, args.at, args.camera)
    except KeyError as exc:
        print(f"error: {exc.args[0]}", file=sys.stderr)
        return 2
    cv2.imwrite(str(args.output), img)
    print(str(args.output))
    return 0


def _ground(args: argparse.Namespace) -> int:
    world = _world(args.scenario)
    if isinstance(world, int):
        return world
    import time

    import cv2

    from hal.sim.ground_cache import cache_dir, cache_key, load_ground

    t0 = time.perf_counter()
    g = load_ground(world)
    print(f"{cache_dir() / cache_key(world)}: {g.geometry.width}x{g.geometry.height} cells of "
          f"{g.geometry.res * 100:.1f} cm in {time.perf_counter() - t0:.1f} s")
    if args.output:
        scale = min(1.0, 1600 / g.geometry.width)
        cv2.imwrite(str(args.output), cv2.resize(g.bgr, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA))
    return 0


def _calibrations(args: argparse.Namespace) -> int:
    from hal.sim.rig import rig_calibrations
    from hal.sim.scenario import load_scenario
    from hal.sim.yaml_lines import ScenarioError
    from modules.lanegeom.calibration_io import save_calibration

    try:
        scenario = load_scenario(args.scenario)
    except (ScenarioError, ValueError, KeyError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    args.output.mkdir(parents=True, exist_ok=True)
    for stem, cal in rig_calibrations(scenario).items():
        path = args.output / f"{stem}.yaml"
        save_calibration(cal, path)
        print(f"{path}: {cal.calibration_id}")
    return 0
