"""Calibration files: YAML with a calibration id, for cameras and LIDARs (thesis Appendix B).

    calibration_id: front_center
    kind: camera                 # or lidar
    image_size: [640, 480]       # camera only
    ground_from_image: [[...], [...], [...]]   # undistorted pixel -> local ground; absent = intrinsics only
    camera_matrix: [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]   # optional
    distortion: [k1, k2, p1, p2, k3]                        # optional
    mount: {x: 0, y: 2.0, z: 1.5, pitch: -8, roll: 0, yaw: 0}   # m, deg; required for lidar
    residuals: {rms_m: 0.03, rms_px: 0.8}                   # optional, written by calibrate
    notes: free text

Errors name the file, the line and the value.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import yaml

from modules.lanegeom.camera import CameraCalibration
from modules.lanegeom.lidar import LidarCalibration
from modules.lanegeom.rotation import Mount
from topics.yamlcheck import yaml_problem

C = TypeVar("C", CameraCalibration, LidarCalibration)

MAX_IMAGE_SIDE = 100_000  # px; far beyond any camera, small enough that a typo is caught
MAX_DISTORTION = 1e6  # |coefficient|; OpenCV's rational model stays well below this


class CalibrationError(ValueError):
    """A calibration file that cannot be used; the message names file, line and value."""


def save_calibration(cal: CameraCalibration | LidarCalibration, path: str | Path) -> None:
    """Write a camera or LIDAR calibration as YAML."""
    Path(path).write_text(dump_calibration(cal))


def dump_calibration(cal: CameraCalibration | LidarCalibration) -> str:
    doc: dict[str, Any] = {"calibration_id": cal.calibration_id}
    if isinstance(cal, LidarCalibration):
        doc["kind"] = "lidar"
        doc["mount"] = cal.mount.to_dict()
    else:
        doc["kind"] = "camera"
        doc["image_size"] = [int(cal.size[0]), int(cal.size[1])]
        if cal.ground_from_image is not None:
            doc["ground_from_image"] = _matrix(cal.ground_from_image)
        if cal.camera_matrix is not None:
            doc["camera_matrix"] = _matrix(cal.camera_matrix)
        if cal.distortion is not None:
            doc["distortion"] = [float(v) for v in np.ravel(cal.distortion)]
        if cal.mount is not None:
            doc["mount"] = cal.mount.to_dict()
    if cal.residuals:
        doc["residuals"] = {k: float(v) for k, v in cal.residuals.items()}
    if cal.notes:
        doc["notes"] = cal.notes
    return yaml.safe_dump(doc, sort_keys=False, width=120, default_flow_style=None)


def load_calibration(path: str | Path) -> CameraCalibration | LidarCalibration:
    """Read a calibration YAML file; raises CalibrationError naming file, line and value."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise CalibrationError(f"{path}: cannot read: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise CalibrationError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    return parse_calibration(text, str(path))


def load_calibration_as(path: str | Path, kind: type[C]) -> C:
    """`load_calibration`, and CalibrationError unless it is a `kind` (camera or LIDAR) one."""
    cal = load_calibration(path)
    if not isinstance(cal, kind):
        want, got = (("camera", "LIDAR") if kind is CameraCalibration else ("LIDAR", "camera"))
        raise CalibrationError(f"{path}: is a {got} calibration, a {want} one is needed")
    return cal


def calibration_problems(path: str | Path, kind: type[CameraCalibration | LidarCalibration]) -> list[str]:
    """Why the file at `path` is not a usable `kind` calibration (empty when it is): what a
    node's preflight reports before anything starts."""
    try:
        load_calibration_as(path, kind)
    except CalibrationError as exc:
        return [str(exc)]
    return []


def parse_calibration(text: str, name: str = "<string>") -> CameraCalibration | LidarCalibration:
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark else "?"
        raise CalibrationError(f"{name}:{line}: not valid YAML: {getattr(exc, 'problem', exc)}") from exc
    if not isinstance(root, yaml.MappingNode):
        raise CalibrationError(f"{name}:1: expected a mapping of calibration fields")
    if bad := yaml_problem(root):  # duplicate keys, aliases that recurse or expand too far
        raise CalibrationError(f"{name}:{bad.line}: {bad.message}")
    fields = {k.value: v for k, v in root.value}
    reader = _Reader(name, fields, root)
    cal_id = reader.string("calibration_id")
    kind = reader.string("kind", "camera")
    residuals = reader.floats_map("residuals")
    notes = reader.string("notes", "")
    if kind == "lidar":
        return LidarCalibration(calibration_id=cal_id, mount=reader.mount(required=True), residuals=residuals, notes=notes)
    if kind != "camera":
        raise CalibrationError(f"{name}:{reader.line('kind')}: kind must be camera or lidar, got {kind!r}")
    size = reader.array("image_size", (2,))
    # Whole pixels only: int() would truncate 1280.9, and 0.5 would become a 0-pixel image.
    if np.any(size != np.round(size)) or np.any(size < 1) or np.any(size > MAX_IMAGE_SIDE):
        raise reader.fail("image_size", f"expected two whole numbers from 1 to {MAX_IMAGE_SIDE}, got {size.tolist()}")
    h = reader.array("ground_from_image", (3, 3), required=False)
    if h is not None:
        # A homography is defined up to scale, so judge singularity by the condition number
        # (scale-free; det underflows at 1e-110 and overflows at 1e300), then bring it to the
        # scale our writers use (largest |entry| 1) so later products neither overflow nor underflow.
        cond = np.linalg.cond(h)
        if not cond < 1.0 / np.finfo(float).eps:
            raise CalibrationError(f"{name}:{reader.line('ground_from_image')}: ground_from_image is singular "
                                   f"(condition number {cond:.3g})")
        h = h / np.abs(h).max()
    k = reader.array("camera_matrix", (3, 3), required=False)
    dist = reader.array("distortion", None, required=False)
    if dist is not None and dist.size not in (4, 5, 8, 12, 14):
        raise CalibrationError(f"{name}:{reader.line('distortion')}: distortion needs 4, 5, 8, 12 or 14 values, got {dist.size}")
    if dist is not None and np.any(np.abs(dist) > MAX_DISTORTION):
        # Real lenses are far below this; a larger value only overflows the lens model later.
        raise reader.fail("distortion", f"values must be within +-{MAX_DISTORTION:g}, got {dist.tolist()}")
    return CameraCalibration(
        calibration_id=cal_id, size=(int(size[0]), int(size[1])), ground_from_image=h,
        camera_matrix=k, distortion=dist, mount=reader.mount(required=False),
        residuals=residuals, notes=notes,
    )


class _Reader:
    """Typed access to the top-level YAML fields, with file:line in every error."""

    def __init__(self, name: str, fields: dict[str, yaml.Node], root: yaml.Node) -> None:
        self.name, self.fields, self.root = name, fields, root

    def line(self, key: str) -> int:
        node = self.fields.get(key, self.root)
        return node.start_mark.line + 1

    def _value(self, key: str, what: str) -> Any:
        """The field's value; an empty one (`key:` and nothing after it) is an error."""
        try:
            value = yaml.constructor.SafeConstructor().construct_object(self.fields[key], deep=True)
        except (yaml.YAMLError, ValueError) as exc:  # e.g. a date that does not exist
            raise self.fail(key, f"expected {what}: {exc}") from None
        if value is None:
            raise self.fail(key, f"expected {what}, got nothing")
        return value

    def fail(self, key: str, what: str) -> CalibrationError:
        return CalibrationError(f"{self.name}:{self.line(key)}: {key}: {what}")

    def string(self, key: str, default: str | None = None) -> str:
        if key not in self.fields:
            if default is None:
                raise CalibrationError(f"{self.name}:{self.line(key)}: missing required field {key!r}")
            return default
        value = self._value(key, "text")
        if not isinstance(value, str | int):
            raise self.fail(key, f"expected text, got {value!r}")
        return str(value)

    def array(self, key: str, shape: tuple[int, ...] | None, required: bool = True) -> np.ndarray | None:
        """Finite numbers of the given shape; `shape` None means a flat list of any length."""
        if key not in self.fields:
            if required:
                raise CalibrationError(f"{self.name}:{self.line(key)}: missing required field {key!r}")
            return None
        value = self._value(key, "numbers")
        # numpy takes `true` as 1 (a 1280x1 image). Text stays accepted: PyYAML reads 1e-3 as text.
        if _has_bool(value):
            raise self.fail(key, f"expected numbers, got {value!r}")
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError, OverflowError):  # OverflowError: an int beyond float range
            raise self.fail(key, f"expected numbers, got {value!r}") from None
        if shape is not None and arr.shape != shape:
            raise self.fail(key, f"expected shape {list(shape)}, got {value!r}")
        if shape is None and arr.ndim != 1:
            raise self.fail(key, f"expected a flat list of numbers, got {value!r}")
        if not np.all(np.isfinite(arr)):
            raise self.fail(key, f"values must be finite, got {value!r}")
        return arr

    def floats_map(self, key: str) -> dict[str, float]:
        if key not in self.fields:
            return {}
        value = self._value(key, "a mapping of numbers")
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a mapping of numbers, got {value!r}")
        try:
            if _has_bool(list(value.values())):  # float() takes `true` as 1
                raise TypeError
            numbers = {str(k): float(v) for k, v in value.items()}
        except (TypeError, ValueError, OverflowError):  # OverflowError: an int beyond float range
            raise self.fail(key, f"expected numbers, got {value!r}") from None
        for k, v in numbers.items():
            if not np.isfinite(v):
                raise self.fail(key, f"{k} must be finite, got {v!r}")
        return numbers

    def mount(self, required: bool) -> Mount | None:
        if "mount" not in self.fields:
            if required:
                raise CalibrationError(f"{self.name}:{self.line('mount')}: missing required field 'mount'")
            return None
        value = self.floats_map("mount")
        unknown = set(value) - {"x", "y", "z", "pitch", "roll", "yaw"}
        if unknown:
            raise self.fail("mount", f"unknown keys {sorted(unknown)} (use x, y, z, pitch, roll, yaw)")
        return Mount(**value)


def _has_bool(value: Any) -> bool:
    """Whether a YAML value, lists nested to any depth, holds a `true` or `false`."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, list):
            stack.extend(item)
        elif isinstance(item, bool):
            return True
    return False


def _matrix(m: np.ndarray) -> list[list[float]]:
    return [[float(v) for v in row] for row in np.asarray(m, dtype=float)]
