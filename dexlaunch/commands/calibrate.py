"""`dexlaunch calibrate`: camera and LIDAR calibration files (thesis Appendix B)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from dexlaunch.commands._args import number

CAMERA_HELP = """\
Make a camera calibration YAML (thesis Appendix B) and print its residuals as JSON.

Sources (combine them):
  --chessboard DIR       intrinsics and lens distortion from chessboard photos
  --intrinsics CAL.yaml  or take them from an existing calibration
  --points PAIRS.csv     ground homography from i,j,x,y point pairs (DEXTER's method)
  --lane-frame IMG       ground homography from straight-road frames: two lane lines,
                         parallel and --lane-width apart, no roll (needs intrinsics)
  --calibration CAL.yaml only draw the grid picture of an existing calibration

--grid-image IMG draws the thesis's Figure 35 (a 1 m grid of ground points) on IMG.

Examples:
  dexlaunch calibrate camera --points pairs.csv --size 640x480 --id front_center -o front.yaml
  dexlaunch calibrate camera --chessboard camera_cal --lane-frame straight_lines1.jpg \\
      --lane-frame straight_lines2.jpg --id udacity -o udacity.yaml --grid-image straight_lines1.jpg
  dexlaunch calibrate camera --calibration udacity.yaml --grid-image frame.jpg -o grid.png
"""

LIDAR_HELP = """\
Make a LIDAR calibration YAML (thesis Appendix B): the scanner's translation (m) and pitch, roll,
yaw (deg) relative to the GPS centre. Prints where the straight-ahead beam meets flat ground.

Example (DEXTER's road LIDAR, meeting the ground about 7 m ahead):
  dexlaunch calibrate lidar --z 1.0 --y 2.0 --meet-ground 7 --id road -o lidar.yaml
"""


MAX_MOUNT_M = 100.0


class UserError(Exception):
    """Bad input: printed without a traceback, exit code 2."""


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("calibrate", help="make camera or LIDAR calibration files",
                                   description="Make camera or LIDAR calibration files (thesis Appendix B).")
    sub = parser.add_subparsers(dest="what", metavar="WHAT")
    parser.set_defaults(func=lambda args: (parser.print_help(), 2)[1])

    cam = sub.add_parser("camera", help="camera calibration from point pairs, chessboards or lane frames",
                         description=CAMERA_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    cam.add_argument("--points", metavar="PAIRS.csv", help="i,j,x,y point pairs (pixels, metres right, metres ahead)")
    cam.add_argument("--chessboard", metavar="DIR", help="folder of chessboard photos (.jpg, .png)")
    cam.add_argument("--pattern", default="9x6", help="inner corners of the board, COLSxROWS, both > 2 (default 9x6)")
    cam.add_argument("--intrinsics", metavar="CAL.yaml", help="take camera matrix and distortion from this file")
    cam.add_argument("--lane-frame", action="append", default=[], metavar="IMG", help="straight-road frame (repeatable)")
    cam.add_argument("--lane-width", type=number(0.0, 10.0, lo_open=True, unit="m"), default=3.7,
                     help="lane width for --lane-frame, m, > 0 and at most 10 (default 3.7)")
    cam.add_argument("--calibration", metavar="CAL.yaml", help="an existing calibration, for --grid-image only")
    cam.add_argument("--size", metavar="WxH",
                     help="image size for --points without photos, sides 1 to 100000 (default: from the photos)")
    cam.add_argument("--ransac-threshold", type=number(0.0, lo_open=True, unit="px"), default=3.0,
                     help="RANSAC cutoff for --points, pixels, > 0 (default 3)")
    cam.add_argument("--id", default="", help="calibration id written into the file (default: output file stem)")
    cam.add_argument("--grid-image", metavar="IMG", help="draw a 1 m ground grid on this image (thesis Figure 35)")
    cam.add_argument("--grid-output", metavar="PNG", help="where the grid picture goes (default: OUT with .grid.png)")
    cam.add_argument("-o", "--output", required=True, help="calibration YAML to write (a .png with --calibration)")
    cam.set_defaults(func=_run_guarded(_camera))

    lid = sub.add_parser("lidar", help="LIDAR mounting calibration",
                         description=LIDAR_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    # A scanner is mounted on the vehicle: 100 m bounds a typo (1e308), not a real mount.
    for axis, unit, limit in (("x", "m right", MAX_MOUNT_M), ("y", "m forward", MAX_MOUNT_M),
                              ("z", "m up", MAX_MOUNT_M), ("pitch", "deg, nose up +", 90.0),
                              ("roll", "deg, right side down +", 180.0), ("yaw", "deg, clockwise +", 180.0)):
        # pitch defaults to None so a --pitch given with --meet-ground can be refused
        lid.add_argument(f"--{axis}", type=number(-limit, limit, unit="m" if unit.startswith("m") else "deg"),
                         default=None if axis == "pitch" else 0.0, help=f"{unit}, -{limit:g} to {limit:g} (default 0)")
    lid.add_argument("--meet-ground", type=number(0.0, lo_open=True, unit="m"), metavar="M",
                     help="set pitch so the centre beam meets flat ground M ahead (> 0)")
    lid.add_argument("--id", default="", help="calibration id (default: output file stem)")
    lid.add_argument("-o", "--output", required=True, help="calibration YAML to write")
    lid.set_defaults(func=_run_guarded(_lidar))


def _run_guarded(fn):
    def run(args: argparse.Namespace) -> int:
        from dexlaunch.commands._outputs import OutputError
        from modules.lanegeom.calibration_io import CalibrationError
        from modules.lanegeom.point_pairs import PairsError

        try:
            return fn(args)
        except (UserError, CalibrationError, PairsError, OutputError) as exc:
            print(f"dexlaunch calibrate: {exc}", file=sys.stderr)
            return 2
        except ValueError as exc:  # a calibration that cannot be computed from good input
            print(f"dexlaunch calibrate: failed: {exc}", file=sys.stderr)
            return 1

    return run


def _parse_pair(text: str, what: str, example: str, minimum: int = 1, maximum: int | None = None) -> tuple[int, int]:
    """`WxH` as two whole numbers, each at least `minimum` (and at most `maximum`)."""
    try:
        a, b = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UserError(f"{what} must look like {example}, got {text!r}") from None
    if a < minimum or b < minimum:
        need = "positive" if minimum == 1 else f"at least {minimum}"
        raise UserError(f"{what}: both numbers must be {need}, got {text!r}")
    if maximum is not None and max(a, b) > maximum:
        raise UserError(f"{what}: both numbers must be at most {maximum}, got {text!r}")
    return a, b


SIZE = "WxH such as 640x480"
PATTERN = "COLSxROWS (inner corners) such as 9x6"


def _read_image(path: str):
    import cv2

    if not Path(path).is_file():
        raise UserError(f"{path}: no such image")
    image = cv2.imread(path, cv2.IMREAD_COLOR)
    if image is None:
        raise UserError(f"{path}: not an image OpenCV can read")
    return image


def _camera(args: argparse.Namespace) -> int:
    from modules.lanegeom import calibrate_camera as cc
    from modules.lanegeom.calibration_io import MAX_IMAGE_SIDE, load_calibration, save_calibration
    from modules.lanegeom.camera import CameraCalibration

    out = Path(args.output)
    cal_id = args.id or out.stem
    report: dict[str, object] = {}
    if args.calibration:
        if args.points or args.chessboard or args.lane_frame:
            raise UserError("--calibration only draws a grid; do not combine it with --points, --chessboard or --lane-frame")
        if not args.grid_image:
            raise UserError("--calibration needs --grid-image")
        from dexlaunch.commands._outputs import check_output_image

        check_output_image(out, "-o")
        cal = _load_camera(args.calibration, load_calibration)
        if cal.ground_from_image is None:
            raise UserError(f"{args.calibration}: has no ground_from_image to draw a grid with")
        _write_grid(cal, args.grid_image, out, "-o")
        print(json.dumps({"grid_image": str(out)}))
        return 0
    if not (args.points or args.lane_frame or args.chessboard):
        raise UserError("give --points, --chessboard or --lane-frame (see --help)")

    k = dist = None
    size_from = "--size"
    # The size is written into the file: bound it as the loader does, or the file is unreadable.
    size = _parse_pair(args.size, "--size", SIZE, maximum=MAX_IMAGE_SIDE) if args.size else None
    pattern = _parse_pair(args.pattern, "--pattern", PATTERN, minimum=3)  # cv2 asserts a board of 3x3 or more
    _check_options(args)
    _check_outputs(args, out)
    if args.intrinsics:
        base = _load_camera(args.intrinsics, load_calibration)
        if base.camera_matrix is None:
            raise UserError(f"{args.intrinsics}: has no camera_matrix")
        k, dist, size = base.camera_matrix, base.distortion, size or base.size
        size_from = f"--intrinsics {args.intrinsics}" if not args.size else "--size"
    if args.chessboard:
        board = _chessboards(args.chessboard, pattern)
        if board.skipped:
            print(f"dexlaunch calibrate: left out {len(board.skipped)} photo(s) not of size {board.size[0]}x{board.size[1]}: "
                  + ", ".join(Path(m).name for m in board.skipped), file=sys.stderr)
        k, dist, size = board.camera_matrix, board.distortion, board.size
        size_from = f"--chessboard {args.chessboard}"
        report["chessboard"] = {"rms_px": board.rms_px, "found": len(board.found), "photos": len(board.found) + len(board.missing),
                                "missing": [Path(m).name for m in board.missing],
                                "skipped": [Path(m).name for m in board.skipped], "k1": float(dist[0])}

    if args.points:
        from modules.lanegeom.point_pairs import read_point_pairs

        ij, xy = read_point_pairs(args.points, size)
        cal = cc.homography_from_pairs(ij, xy, size, cal_id, k, dist, args.ransac_threshold)
    elif args.lane_frame:
        cal = _from_lanes(args.lane_frame, k, dist, size, size_from, args.lane_width, cal_id)
    else:  # intrinsics only: no ground mapping yet
        cal = CameraCalibration(cal_id, size, None, k, dist, notes="intrinsics only: no ground homography yet")
    report["residuals"] = cal.residuals
    save_calibration(cal, out)
    report["calibration"] = str(out)
    if args.grid_image:
        grid_out = _grid_output(args, out)
        _write_grid(cal, args.grid_image, grid_out, "--grid-output" if args.grid_output else "-o")
        report["grid_image"] = str(grid_out)
    print(json.dumps(report, indent=2))
    return 0


def _grid_output(args: argparse.Namespace, out: Path) -> Path:
    return Path(args.grid_output) if args.grid_output else out.with_suffix(".grid.png")


def _check_options(args: argparse.Namespace) -> None:
    """Conflicting or missing options, refused before any photo is read (a run can take minutes)."""
    if args.intrinsics and args.chessboard:
        raise UserError("choose one source of intrinsics: --chessboard or --intrinsics")
    if args.chessboard and args.size:
        raise UserError(f"--size {args.size}: the size comes from the --chessboard photos; do not give both")
    if args.points and args.lane_frame:
        raise UserError("choose one ground source: --points or --lane-frame")
    if args.points and not (args.size or args.chessboard or args.intrinsics):
        raise UserError("--points needs --size WxH (or --chessboard / --intrinsics)")
    if args.lane_frame and not (args.chessboard or args.intrinsics):
        raise UserError("--lane-frame needs intrinsics: give --chessboard or --intrinsics")
    if args.grid_image and not (args.points or args.lane_frame):
        raise UserError("--grid-image needs a ground source: --points or --lane-frame")


def _check_outputs(args: argparse.Namespace, out: Path) -> None:
    """Before any photo is read: the calibration and the grid picture can be written."""
    from dexlaunch.commands._outputs import check_output_file, check_output_image

    check_output_file(out, "-o")
    if args.grid_image:
        check_output_image(_grid_output(args, out), "--grid-output" if args.grid_output else "-o (its .grid.png)")


def _load_camera(path: str, load):
    from modules.lanegeom.camera import CameraCalibration

    cal = load(path)
    if not isinstance(cal, CameraCalibration):
        raise UserError(f"{path}: is a {type(cal).__name__}, not a camera calibration")
    return cal


def _chessboards(folder: str, pattern: tuple[int, int]):
    from modules.lanegeom.calibrate_camera import calibrate_chessboards

    root = Path(folder)
    if not root.is_dir():
        raise UserError(f"{folder}: not a folder")
    files = sorted(p for p in root.iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png", ".bmp"))
    if not files:
        raise UserError(f"{folder}: no .jpg/.png images")
    # One line a photo: the fallback detector takes seconds on a photo without the board.
    return calibrate_chessboards([(str(p), _read_image(str(p))) for p in files], pattern,
                                 progress=lambda line: print(line, file=sys.stderr, flush=True))


def _from_lanes(frames: list[str], k, dist, size, size_from: str, lane_width: float, cal_id: str):
    import cv2

    from modules.lanegeom.calibrate_lanes import (
        calibration_from_lanes,
        find_lane_lines,
        lane_geometry,
    )

    if k is None:
        raise UserError("--lane-frame needs intrinsics: give --chessboard or --intrinsics")
    if lane_width <= 0:
        raise UserError(f"--lane-width must be > 0, got {lane_width}")
    images = [(frame, _read_image(frame)) for frame in frames]
    # The intrinsics (and the homography) hold for one image size: a frame of another size
    # (another camera, or a resized copy) would give a calibration that is silently wrong.
    if size is None:
        size, size_from = (images[0][1].shape[1], images[0][1].shape[0]), f"--lane-frame {images[0][0]}"
    for frame, image in images:
        got = (image.shape[1], image.shape[0])
        if got != tuple(size):
            raise UserError(f"--lane-frame {frame}: the image is {got[0]}x{got[1]} but {size_from} "
                            f"is for {size[0]}x{size[1]}")
    geometries = []
    for frame, image in images:
        und = cv2.undistort(image, k, dist) if dist is not None else image
        try:
            geometries.append(lane_geometry(find_lane_lines(und), k, lane_width))
        except ValueError as exc:
            raise ValueError(f"{frame}: {exc}") from None
    cal = calibration_from_lanes(geometries, k, dist, size, cal_id)
    cal.notes = (f"ground from {len(frames)} straight-road frame(s): lane lines {lane_width} m apart, no roll; "
                 "origin on the ground below the camera")
    return cal


def _write_grid(cal, image_path: str, out: Path, option: str) -> None:
    from dexlaunch.commands._outputs import write_image
    from modules.lanegeom.grid import draw_ground_grid

    write_image(out, draw_ground_grid(_read_image(image_path), cal), option)


def _lidar(args: argparse.Namespace) -> int:
    import numpy as np

    from dexlaunch.commands._outputs import check_output_file
    from modules.lanegeom.calibration_io import save_calibration
    from modules.lanegeom.lidar import LidarCalibration, pitch_to_meet_ground
    from modules.lanegeom.rotation import Mount

    out = Path(args.output)
    check_output_file(out, "-o")
    if args.meet_ground is not None and args.pitch is not None:
        raise UserError(f"--pitch {args.pitch:g}: --meet-ground {args.meet_ground:g} sets the pitch; give one of them")
    pitch = args.pitch or 0.0
    if args.meet_ground is not None:
        if args.meet_ground <= 0 or args.z <= 0:
            raise UserError(f"--meet-ground needs a positive distance and --z above ground, got {args.meet_ground} and {args.z}")
        pitch = pitch_to_meet_ground(args.z, args.meet_ground)
    cal = LidarCalibration(args.id or out.stem, Mount(args.x, args.y, args.z, pitch, args.roll, args.yaw))
    # Where the straight-ahead beam (90 deg) meets the ground plane z = 0.
    origin, tip = cal.scan_to_local(np.array([0.0, 1.0]), start_angle=90.0, resolution=0.0)
    ray = tip - origin
    meets = None if ray[2] >= 0 else float(origin[1] + ray[1] * origin[2] / -ray[2])
    save_calibration(cal, out)
    print(json.dumps({"calibration": str(out), "mount": cal.mount.to_dict(), "centre_beam_meets_ground_at_y_m": meets}, indent=2))
    return 0
