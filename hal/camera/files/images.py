"""`images:DIR/*.png?fps=10`: a folder of images, in sorted name order, as a camera.

Timing: `fps=` if given, else the sidecar DIR/timestamps.csv (hal.camera.files.timestamps). A
plain directory means every file in it (DIR/*). A file that cannot be decoded (cut short, not an
image) is skipped and counted (BadFrame); a folder where none decodes is not there (yet).
"""

from __future__ import annotations

import glob
from pathlib import Path

import cv2
import numpy as np

from hal.camera.errors import BadFrame, CameraDisconnected, CameraNotFound
from hal.camera.files.common import PARAMS
from hal.camera.files.playback import PlaybackCamera
from hal.camera.files.timeline import Timeline
from hal.camera.files.timestamps import TimestampFileError, read_timestamps, sidecar_for_images
from hal.camera.registry import register_backend
from hal.camera.spec import CameraSpec

_IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".tif", ".tiff"}


def list_images(pattern: str) -> tuple[Path, list[Path]]:
    """The folder and the sorted image files a pattern names; a folder means DIR/*. Only image
    suffixes count, so `DIR/*` leaves out the sidecar DIR/timestamps.csv as a plain folder does."""
    path = Path(pattern).expanduser()
    if path.is_dir():
        folder, files = path, list(path.iterdir())
    else:
        folder, files = path.parent, [Path(p) for p in glob.glob(str(path))]
    return folder, sorted(p for p in files if p.suffix.lower() in _IMAGE_SUFFIXES and p.is_file())


def truncated_jpeg(path: Path, data: bytes) -> bool:
    """A JPEG (by its start-of-image marker) that does not end with the end-of-image marker
    (trailing padding aside): the file was cut short."""
    if data[:2] != b"\xff\xd8":
        return False
    return not data.rstrip(b"\x00\r\n\t ").endswith(b"\xff\xd9")


class ImageFolderCamera(PlaybackCamera):
    def __init__(self, spec: CameraSpec) -> None:
        opts = spec.take(PARAMS)
        if not spec.target:
            raise spec.error("images:", "no pattern; expected images:DIR/*.png?fps=10")
        self.folder, self.files = list_images(spec.target)
        if not self.files:
            raise CameraNotFound(f"camera {spec.text}: no image files match {spec.target}")
        sidecar = sidecar_for_images(self.folder)
        rows = read_timestamps(sidecar)
        if rows is not None and len(rows) != len(self.files):
            raise TimestampFileError(  # the sidecar does not fit its folder: bad input
                f"camera {spec.text}: {sidecar} has {len(rows)} rows for {len(self.files)} images"
            )
        if opts["fps"] is None and rows is None:
            raise spec.error("fps", f"no ?fps= and no {sidecar}: say the frame rate")
        super().__init__(spec, Timeline(len(self.files), opts["fps"], rows), opts["loop"], opts["pace"], opts["stamps"])
        self._first: tuple[int, np.ndarray] | None = None
        self._first = self._probe()
        self.info.height, self.info.width = self._first[1].shape[:2]
        self.info.description = f"{len(self.files)} images in {self.folder}"

    def _probe(self) -> tuple[int, np.ndarray]:
        """The first image that decodes (for the size); the others are skipped when played."""
        reason = ""
        for index in range(len(self.files)):
            try:
                return index, self._load(index)
            except BadFrame as exc:
                reason = str(exc)
        raise CameraNotFound(f"camera {self.spec.text}: none of the {len(self.files)} image "
                             f"files decodes; last: {reason}")

    def _load(self, index: int) -> np.ndarray:
        first = self._first
        if first is not None and index == first[0]:
            self._first = None  # decoded once already, by the size probe
            return first[1]
        path = self.files[index]
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise CameraDisconnected(f"camera {self.spec.text}: {path} disappeared") from None
        except OSError as exc:
            raise BadFrame(f"camera {self.spec.text}: cannot read image {path}: "
                           f"{exc.strerror or exc}") from None
        if truncated_jpeg(path, data):
            # libjpeg decodes what is there, pads the rest grey and only warns
            # ("Premature end of JPEG file"), so cv2 would hand back a broken frame.
            raise BadFrame(f"camera {self.spec.text}: cannot decode image {path}: "
                           "truncated JPEG (no end-of-image marker)")
        img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR) if data else None
        if img is None:
            raise BadFrame(f"camera {self.spec.text}: cannot decode image {path}")
        return img


register_backend("images", ImageFolderCamera)
