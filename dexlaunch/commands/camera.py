"""`dexlaunch camera`: find cameras and grab frames (thesis 4.2; hal.camera)."""

from __future__ import annotations

import argparse
import json
import sys

from dexlaunch.commands._args import count, number

SPEC_HELP = """\
Camera specs (as in a manifest):
  v4l2:/dev/video0?width=640&height=480&fps=15&format=YUYV   UVC/V4L2 camera (format YUYV|UYVY|GREY|MJPG)
  iidc:00074813000000ab?mode=640x480_YUV422&fps=15           IIDC firewire camera by GUID (empty: the first)
  file:drive.avi?fps=15&loop=1                               video file (timing: fps=, else drive.avi.timestamps.csv)
  images:frames/*.png?fps=10                                 image folder (timing: fps=, else frames/timestamps.csv)
  sim:front_center                                           simulated camera (hal.sim)
"""

LIST_HELP = """\
List the cameras on this computer: V4L2 capture devices (/dev/video*, with each pixel format,
size and frame rate the driver offers) and IIDC firewire cameras (through libdc1394, with their
video modes and rates). --json prints one JSON object instead.
"""

GRAB_HELP = "Grab one frame from a camera and write it as an image (PNG, JPEG, ... by the suffix).\n\n" + SPEC_HELP



def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("camera", help="list cameras, grab a frame",
                                   description="List cameras and grab frames (thesis 4.2).\n\n" + SPEC_HELP,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="what", metavar="ACTION")
    parser.set_defaults(func=lambda args: (parser.print_help(), 2)[1])

    ls = sub.add_parser("list", help="list V4L2 and IIDC cameras with their modes", description=LIST_HELP,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    ls.add_argument("--json", action="store_true", help="print JSON instead of text")
    ls.add_argument("--devices", default="/dev/video*", metavar="GLOB",
                    help="V4L2 device nodes to probe (default /dev/video*)")
    ls.set_defaults(func=_list)

    grab = sub.add_parser("grab", help="grab one frame to an image file", description=GRAB_HELP,
                          formatter_class=argparse.RawDescriptionHelpFormatter)
    grab.add_argument("spec", help="camera spec, e.g. v4l2:/dev/video0?width=640&height=480")
    grab.add_argument("-o", "--output", required=True, metavar="FILE", help="image to write, e.g. frame.png")
    grab.add_argument("--skip", type=count, default=0, metavar="N",
                      help="frames to drop first, so auto exposure can settle (default 0)")
    grab.add_argument("--timeout", type=number(0.0, lo_open=True, unit="s"), default=5.0, metavar="S",
                      help="seconds to wait for each frame (default 5); a recording whose next "
                           "frame is due later fails after S s (exit 1)")
    grab.set_defaults(func=_grab)


def _list(args: argparse.Namespace) -> int:
    from hal.camera.errors import CameraError, MissingLibrary
    from hal.camera.v4l2.query import list_devices

    devices, skipped = list_devices(args.devices)
    iidc: list[dict[str, object]] = []
    iidc_note = ""
    try:
        from hal.camera.iidc.backend import list_cameras

        iidc = list_cameras()
    except MissingLibrary as exc:
        iidc_note = str(exc)
    except CameraError as exc:
        iidc_note = f"IIDC: {exc}"
    if args.json:
        out = {
            "v4l2": [{"path": d.path, "card": d.card, "driver": d.driver, "bus": d.bus_info,
                      "modes": {m.fourcc: {f"{w}x{h}": r for (w, h), r in m.sizes.items()} for m in d.modes}}
                     for d in devices],
            "v4l2_skipped": skipped, "iidc": iidc, "iidc_note": iidc_note,
        }
        print(json.dumps(out, indent=1))
        return 0
    print("V4L2 cameras:")
    if not devices:
        print(f"  none found ({args.devices} matched no capture device)")
    for d in devices:
        print(f"  {d.path}  {d.card} ({d.driver}, {d.bus_info})")
        for m in d.modes:
            sizes = ", ".join(f"{w}x{h}@{'/'.join(f'{r:g}' for r in rs) or '?'}" for (w, h), rs in m.sizes.items())
            print(f"    {m.fourcc} ({m.description}): {sizes}")
    for line in skipped:
        print(f"  skipped: {line}")
    print("IIDC cameras:")
    if iidc_note:
        print(f"  {iidc_note}")
    elif not iidc:
        print("  none found (libdc1394 sees no camera on any firewire bus)")
    for c in iidc:
        print(f"  iidc:{c['guid']}  {c.get('vendor', '')} {c.get('model', '')} unit {c['unit']}")
        for name, rates in dict(c.get("modes", {})).items():  # type: ignore[call-overload]
            print(f"    {name}: {', '.join(f'{r:g}' for r in rates) or '-'} fps")
    return 0


def _grab(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dexlaunch.commands._outputs import OutputError, check_output_image, write_image
    from hal.camera import CameraError, SpecError, open_camera, to_bgr
    from hal.camera.files.timestamps import TimestampFileError

    out = Path(args.output)
    try:
        check_output_image(out, "-o")  # before the wait, not after it
    except OutputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        cam = open_camera(args.spec)
    except (SpecError, TimestampFileError) as exc:  # bad input: the spec, or its sidecar file
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except CameraError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    try:
        for _ in range(args.skip + 1):
            frame = cam.read(args.timeout)
    except CameraError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        cam.close()
    try:
        write_image(out, to_bgr(frame.data, frame.encoding), "-o")
    except OutputError as exc:  # checked above, so the disk or folder changed meanwhile
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps({"output": str(out), "width": frame.width, "height": frame.height,
                      "encoding": frame.encoding.value, "sequence": frame.sequence,
                      "stamp_ns": frame.stamp_ns, "exposure_us": frame.exposure_us}))
    return 0
