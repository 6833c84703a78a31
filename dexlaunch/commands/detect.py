"""`dexlaunch detect DETECTOR INPUT`: run one road detector (thesis 6, 7) on images, a video or a log."""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dexlaunch.commands._args import count
from dexlaunch.commands._frame_names import unique_names

HELP = """\
Run one road detection module of thesis sections 6 and 7 on recorded data and print what it
finds: one line per frame, or with --json one JSON object per frame holding the fits in the
local frame (x = a*y^2 + b*y + c, metres, +x right, +y forward), their confidence, valid length,
position and kind, and how many candidates each filter removed.

DETECTOR is one of: edge_crawler, rake_edge, color_roadbed, texture_road, side_camera,
lidar_road. INPUT is an image, a folder of images (sorted by name), a video file, or an MCAP
log (camera frames of --camera, or for lidar_road the LIDAR scans plus the physical state).

--overlay OUTDIR writes one PNG per frame in the thesis's style: curves or scanlines found (red),
fits kept (green, with confidence), fits rejected by each filter (one colour per filter, named in
the legend), edge points (yellow) and the predicted lines of --context (blue dashes). Frame names
are made safe as file names ([A-Za-z0-9._-]) and unique in a run (a repeat gets -2, -3, ...).

Damaged input is skipped and the rest run: a folder's unreadable images (named, then counted at
the end: exit 2), a log's records that do not decode (counted per topic at the end: exit 1), and a
video that ends before its frame count (exit 1).

Examples:
  dexlaunch detect rake_edge ../shared/data/udacity-calibration/test_images \\
      --calibration modules/lanegeom/data/udacity.yaml --overlay /tmp/rake
  dexlaunch detect edge_crawler run.mcap --camera front_center --calibration front_center.yaml --json
"""

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".ppm", ".pgm", ".tif", ".tiff"}


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("detect", help="run a road detector on images, a video or a log",
                              description=HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("detector", metavar="DETECTOR", help="edge_crawler, rake_edge, color_roadbed, texture_road, "
                   "side_camera or lidar_road")
    p.add_argument("input", metavar="INPUT", type=Path, help="image, folder of images, video or .mcap log")
    p.add_argument("--calibration", type=Path, metavar="CAL",
                   help="calibration YAML of the camera (or the LIDAR for lidar_road); required")
    p.add_argument("--context", type=Path, metavar="CTX.yaml",
                   help="a road context (RoadContext fields: predicted_lines, straight, lane_width, ...)")
    p.add_argument("--params", default="{}", metavar="JSON",
                   help="detector parameters as a JSON object, e.g. '{\"downsample\": 2}'")
    p.add_argument("--camera", default="", help="log input: camera id of the frames (default: the first), "
                   "or the LIDAR id for lidar_road (default: road)")
    p.add_argument("--json", action="store_true", help="print one JSON object per frame")
    p.add_argument("--overlay", type=Path, metavar="OUTDIR", help="write overlay pictures to OUTDIR")
    p.add_argument("--limit", type=count, default=0, help="stop after this many frames (0 = all; not negative)")
    p.set_defaults(func=run)


def _fail(msg: str, code: int = 2) -> int:
    print(f"dexlaunch detect: {msg}", file=sys.stderr)
    return code


def run(args: argparse.Namespace) -> int:
    from modules.detect_common.catalog import DETECTORS

    if args.detector not in DETECTORS:
        return _fail(f"unknown detector {args.detector!r}; choose one of {', '.join(DETECTORS)}")
    if not args.input.exists():
        return _fail(f"{args.input}: no such file or folder")
    if args.calibration is None:
        return _fail("--calibration CAL is required (a lanegeom calibration YAML)")
    try:
        params = json.loads(args.params)
    except json.JSONDecodeError as exc:
        return _fail(f"--params: not JSON at column {exc.colno}: {exc.msg} (got {args.params!r})")
    if not isinstance(params, dict):
        return _fail(f"--params: expected a JSON object, got {args.params!r}")
    from pydantic import ValidationError

    from modules.detect_common.context import ContextFileError, load_context
    from modules.detect_common.ground import frame_size_problem
    from modules.lanegeom import CalibrationError, load_calibration

    entry = DETECTORS[args.detector]
    core_cls, params_cls = entry.load()
    try:
        cal = load_calibration(args.calibration)
        ctx = load_context(args.context) if args.context else None
        core = core_cls(params_cls.model_validate(params))
    except (CalibrationError, ContextFileError) as exc:
        return _fail(str(exc))
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(x) for x in err["loc"])
        return _fail(f"--params: {where}: {err['msg']} (got {err.get('input')!r})")
    want = "lidar" if entry.sensor == "lidar" else "camera"
    if (type(cal).__name__ == "LidarCalibration") != (want == "lidar"):
        return _fail(f"{args.calibration}: is not a {want} calibration, which {args.detector} needs")
    if want == "camera" and cal.ground_from_image is None:
        return _fail(f"{args.calibration}: has no ground_from_image (intrinsics only); add a lane frame with "
                     f"dexlaunch calibrate camera --intrinsics {args.calibration} --lane-frame IMG -o CAL.yaml "
                     "(or --points PAIRS.csv)")
    if args.overlay:
        problem = _overlay_problem(args.overlay)
        if problem:
            return _fail(f"--overlay {args.overlay}: {problem}")
    skipped = Skipped()
    if entry.sensor == "lidar":
        frames = _lidar_frames(args.input, args.camera or "road", skipped)
    else:
        frames = _camera_frames(args.input, args.camera, skipped)
    n = 0
    code = 0
    try:
        for name, stamp, data in unique_names(frames):
            if want == "camera" and (why := frame_size_problem(cal, data.shape[1], data.shape[0])):
                skipped.misshapen(name, why)  # stretched onto the ground, it gives wrong lines
                continue
            _one(args, core, cal, ctx, name, stamp, data)
            n += 1
            if args.limit and n >= args.limit:
                break
    except InputError as exc:
        return _fail(str(exc))
    except DamagedInput as exc:  # docs/logs.md: read up to the damage, say where, exit 1
        code = _fail(f"{exc}; read {n} frame{'' if n == 1 else 's'} before it", code=1)
    except OutputError as exc:
        code = _fail(str(exc), code=1)
    code = max(code, skipped.report(args.input))
    if n == 0 and code == 0:
        return _fail(f"{args.input}: no frames found")
    return code


def _overlay_problem(folder: Path) -> str:
    """Why overlay pictures cannot be written to `folder` (made if missing), or ''."""
    import tempfile

    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        return "exists and is not a folder"
    except OSError as exc:
        return f"cannot make the folder: {exc.strerror or exc}"
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        return f"cannot write in the folder: {exc.strerror or exc}"
    return ""


class InputError(ValueError):
    """An input that cannot be read; the message names the file."""


class DamagedInput(Exception):
    """A log read up to damage (truncated, a bad chunk); the message names the file and byte."""


class OutputError(Exception):
    """An overlay picture that could not be written; the message names the file."""


@dataclass
class Skipped:
    """Input a run left out and went on without; said after the last frame, so one bad record or
    file does not cost the good ones after it, and the exit code still tells of it."""

    dropped: dict[str, tuple[int, str]] = field(default_factory=dict)  # log topic -> (records, first reason)
    unreadable: int = 0  # files of a folder
    tried: int = 0
    video_end: str = ""  # a video that ended before the frame count of its container
    wrong_shape: tuple[int, str] = (0, "")  # frames whose shape is not the calibration's

    def misshapen(self, name: str, why: str) -> None:
        n, first = self.wrong_shape
        self.wrong_shape = (n + 1, first or f"{name}: {why}")

    def drop(self, topic: str, reason: str) -> None:
        n, first = self.dropped.get(topic, (0, reason))
        self.dropped[topic] = (n + 1, first)

    def report(self, path: Path) -> int:
        """One line per kind of thing left out; the exit code it calls for (0 if nothing)."""
        code = 0
        if self.dropped:  # a damaged log (docs/logs.md): exit 1
            total = sum(n for n, _ in self.dropped.values())
            per = ", ".join(f"{t} {n} (first: {why})" for t, (n, why) in self.dropped.items())
            records = f"{total} record{'' if total == 1 else 's'}"
            code = max(code, _fail(f"{path}: dropped {records} that did not decode: {per}", 1))
        if self.video_end:
            code = max(code, _fail(f"{path}: {self.video_end}", 1))
        if self.wrong_shape[0]:  # bad input for this calibration: exit 2
            n, first = self.wrong_shape
            code = max(code, _fail(f"{path}: {n} frame{'' if n == 1 else 's'} left out, not of the "
                                   f"calibration's shape (first: {first})", 2))
        if self.unreadable:  # bad input, as one unreadable image: exit 2
            code = max(code, _fail(f"{path}: {self.unreadable} of {self.tried} files could not be read", 2))
        return code


def _camera_frames(path: Path, camera: str, skipped: Skipped) -> Iterator[tuple[str, int, Any]]:
    """(name, stamp ns, BGR image) of every frame of an image, folder, video or log."""
    import cv2

    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
        stems = Counter(f.stem for f in files)
        for k, f in enumerate(files):
            skipped.tried += 1
            try:
                img = _read_image(f)
            except InputError as exc:  # name it now, go on with the rest, count it at the end
                _fail(str(exc))
                skipped.unreadable += 1
                continue
            # a.png and a.jpg both: keep the suffix, or their JSON rows and overlays would collide
            yield (f.stem if stems[f.stem] == 1 else f.name), k, img
    elif path.suffix.lower() in IMAGE_SUFFIXES:
        yield path.stem, 0, _read_image(path)
    elif path.suffix.lower() == ".mcap":
        yield from _log_frames(path, camera, skipped)
    else:
        cap = cv2.VideoCapture(str(path))
        if not cap.isOpened():
            raise InputError(f"{path}: not an image, folder, MCAP log or readable video")
        # a cut-off video reads as a shorter good one; the container's count (0 if unknown) tells
        total = cap.get(cv2.CAP_PROP_FRAME_COUNT)
        k = 0
        try:
            while True:
                ok, img = cap.read()
                if not ok:
                    break
                yield f"{path.stem}_{k:05d}", int(cap.get(cv2.CAP_PROP_POS_MSEC) * 1e6), img
                k += 1
        finally:
            cap.release()
        if k < total:
            skipped.video_end = f"video ended after {k} of {int(total)} frames (truncated or damaged?)"


def _read_image(path: Path) -> Any:
    """The BGR image of a file; InputError for an unreadable or cut-off one. libjpeg decodes a
    truncated JPEG (grey below the cut) with only a warning, so its end-of-image marker is checked."""
    import cv2
    import numpy as np

    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if data[:3] == b"\xff\xd8\xff" and not data.rstrip(b"\x00\r\n\t ").endswith(b"\xff\xd9"):
        raise InputError(f"{path}: not a readable image (JPEG cut off: no end-of-image marker FFD9)")
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR) if data else None
    if img is None:
        raise InputError(f"{path}: not a readable image")
    return img


def _log_frames(path: Path, camera: str, skipped: Skipped) -> Iterator[tuple[str, int, Any]]:
    from logs.reader import LogOpenError, LogReader
    from modules.detect_common.frame import frame_to_bgr
    from topics.codec import DecodeError, decode
    from topics.messages import CameraFrame

    try:
        reader = LogReader(str(path))
    except (LogOpenError, OSError) as exc:
        raise InputError(f"{path}: cannot open the log: {exc}") from None
    with reader:
        topics = [t for t in reader.topics() if t.startswith("dex/camera/") and t.endswith("/frame")]
        want = f"dex/camera/{camera}/frame" if camera else (topics[0] if topics else "")
        if want not in topics:
            _raise_damage(path, reader)
            raise InputError(f"{path}: no frames of camera {camera or '(any)'!r}; the log has {topics}")
        for rec in reader.messages(keep=lambda t: t == want):
            try:
                frame = decode(CameraFrame, rec.data)
            except DecodeError as exc:  # one bad record: drop it, keep the good ones
                skipped.drop(want, exc.reason)
                continue
            yield f"{frame.camera_id}_{frame.sequence:06d}", frame.stamp, frame_to_bgr(frame)
        _raise_damage(path, reader)


def _raise_damage(path: Path, reader: Any) -> None:
    """DamagedInput when the log was read only up to damage (`LogReader.damage`)."""
    if reader.damage:
        raise DamagedInput(f"{path}: damaged log, read up to the damage: {reader.damage}")


def _lidar_frames(path: Path, lidar: str, skipped: Skipped) -> Iterator[tuple[str, int, Any]]:
    """(name, stamp, (scan, motion since the last scan, clear first)) of a log's LIDAR scans;
    the motion is dead-reckoned from the newest physical state (speed, yaw rate) before each
    scan, as the live node does (modules/lidar_road/core.py scan_step)."""
    if path.suffix.lower() != ".mcap":
        raise InputError(f"{path}: lidar_road reads MCAP logs (dex/lidar/{lidar}/scan and dex/vehicle/state)")
    from logs.reader import LogOpenError, LogReader
    from modules.lidar_road.core import scan_step
    from topics.codec import DecodeError, decode
    from topics.messages import LidarScan, PhysicalState

    try:
        reader = LogReader(str(path))
    except (LogOpenError, OSError) as exc:
        raise InputError(f"{path}: cannot open the log: {exc}") from None
    want = f"dex/lidar/{lidar}/scan"
    with reader:
        if want not in reader.topics():
            _raise_damage(path, reader)
            raise InputError(f"{path}: no {want} in the log; it has {sorted(reader.topics())}")
        state = None
        last = None
        for rec in reader.messages(keep=lambda t: t in (want, "dex/vehicle/state")):
            try:
                msg = decode(PhysicalState if rec.topic == "dex/vehicle/state" else LidarScan, rec.data)
            except DecodeError as exc:  # dropped: a bad state leaves the newest good one in use
                skipped.drop(rec.topic, exc.reason)
                continue
            if isinstance(msg, PhysicalState):
                state = msg
                continue
            scan = msg
            # The live node's rule: a stamp that goes back or jumps clears the memory.
            motion, restart = scan_step(last, scan.stamp,
                                        None if state is None else (state.speed, state.yaw_rate))
            last = scan.stamp
            yield f"{lidar}_{scan.scan_index:06d}", scan.stamp, (scan, motion, restart)
        _raise_damage(path, reader)


def _one(args: argparse.Namespace, core: Any, cal: Any, ctx: Any, name: str, stamp: int, data: Any) -> None:
    import time

    t0 = time.perf_counter()
    if isinstance(data, tuple):  # a LIDAR scan, the motion since the previous one, a restart
        scan, motion, restart = data
        if restart:
            core.clear()
        det = core.detect(scan, cal, ctx, motion)
    else:
        det = core.detect(data, cal, ctx)
    ms = (time.perf_counter() - t0) * 1e3
    fits = [f.model_dump(mode="json") for f in det.line_fits(args.detector)]
    if args.json:
        print(json.dumps({"frame": name, "stamp": stamp, "detector": args.detector, "ms": round(ms, 2),
                          "fits": fits, "rejected": det.counts()}), flush=True)
    else:
        desc = ", ".join(f"x={f['c']:+.2f}{f['b']:+.3f}y{f['a']:+.5f}y^2 conf {f['confidence']:.2f} "
                         f"to {f['valid_length']:.0f} m" for f in fits)
        print(f"{name}: {len(fits)} lines ({ms:.1f} ms){': ' + desc if desc else ''}", flush=True)
    if args.overlay and hasattr(data, "shape"):
        import cv2

        from modules.detect_common.context import predicted_fits
        from modules.detect_common.overlay import draw_overlay

        img = draw_overlay(data, cal, det, predicted_fits(ctx), title=f"{args.detector} {name}")
        out = args.overlay / f"{name}_{args.detector}.png"
        try:
            ok = cv2.imwrite(str(out), img)
        except cv2.error:
            ok = False
        if not ok:
            raise OutputError(f"{out}: cannot write the overlay picture")
