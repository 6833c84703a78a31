"""Overlay pictures for docs/detectors.md (issue 9: 'save the overlays for a person to look at').

    python -m modules.detect_common.gallery [OUTDIR]   # default docs/img/detectors

Real frames: the Udacity straight-road frames through Edge Crawler and Rake Edge with
lanegeom's udacity.yaml. Synthetic frames: each camera detector on the scene where it works and
on its weak case (detect_common.drive).
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

from modules.detect_common.catalog import DETECTORS
from modules.detect_common.drive import scene_road
from modules.detect_common.overlay import draw_overlay
from modules.detect_common.synthetic import GroundGrid, dexter_camera, render, side_camera
from modules.lanegeom import CameraCalibration, load_calibration
from topics.messages.lines import RoadContext

REPO = Path(__file__).resolve().parents[2]
UDACITY = REPO.parent / "shared" / "data" / "udacity-calibration" / "test_images"

SYNTHETIC = [
    ("edge_crawler", "nqe"), ("rake_edge", "nqe"), ("rake_edge", "nqe_shadows"),
    ("color_roadbed", "plumbrook"), ("color_roadbed", "wide"), ("texture_road", "plumbrook"),
    ("texture_road", "paved_border"), ("side_camera", "plumbrook"),
]


def save(img: np.ndarray, path: Path, width: int = 640) -> None:
    h, w = img.shape[:2]
    small = cv2.resize(img, (width, round(h * width / w)), interpolation=cv2.INTER_AREA)
    cv2.imwrite(str(path), small, [cv2.IMWRITE_JPEG_QUALITY, 88])


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else REPO / "docs" / "img" / "detectors"
    out.mkdir(parents=True, exist_ok=True)
    cal = load_calibration(REPO / "modules" / "lanegeom" / "data" / "udacity.yaml")
    assert isinstance(cal, CameraCalibration)
    for name in ("straight_lines1", "straight_lines2", "test1"):
        img = cv2.imread(str(UDACITY / f"{name}.jpg"))
        for det_name, params in (("edge_crawler", {"downsample": 2, "min_length_px": 12}), ("rake_edge", {})):
            core_cls, p_cls = DETECTORS[det_name].load()
            det = core_cls(p_cls(**params)).detect(img, cal)
            save(draw_overlay(img, cal, det, title=f"{det_name} {name}"), out / f"udacity_{name}_{det_name}.jpg")
    for det_name, scene in SYNTHETIC:
        core_cls, p_cls = DETECTORS[det_name].load()
        c = (side_camera(left=True) if det_name == "side_camera" else dexter_camera()).calibration("sim")
        road = scene_road(scene, 3)
        ctx = RoadContext(stamp=0, lane_width=7.0 if scene == "wide" else 3.6, num_lanes=2)
        det = core_cls(p_cls()).detect(render(road, GroundGrid(c), 3), c, ctx)
        img = render(road, GroundGrid(c), 3)
        save(draw_overlay(img, c, det, title=f"{det_name} {scene}"), out / f"synthetic_{scene}_{det_name}.jpg")
    print(f"wrote {len(list(out.glob('*.jpg')))} overlays to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
