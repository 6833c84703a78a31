"""Synthetic drives for the evaluation (stand-ins for hal/sim's presets until its cameras land).

Each scene is a sequence of roads seen from a vehicle weaving in its lane on a gently curving
road; `scene_road(scene, k)` gives frame k's road in the vehicle's local frame.
"""

from __future__ import annotations

import numpy as np

from modules.detect_common.synthetic import LidarRoad, Road, two_lane_road

PAVEMENT = (100, 101, 103)  # a parking lot or sidewalk of about the road's colour and grain

CAMERA_SCENES = {
    "nqe": "painted lines, grass beyond 0.4 m of pavement (thesis 10.5)",
    "nqe_shadows": "nqe with tree shadows and cracks across the road (Rake Edge's weak case, 6.1)",
    "plumbrook": "paved, unpainted, grass edges (thesis 10.4)",
    "paved_border": "unpainted road bordered by pavement of nearly its colour and grain (Color Roadbed's and "
                    "Texture's weak case, 6.2, 6.3)",
    "wide": "unpainted road wider than the camera's view (Color Roadbed's weak case, 6.2)",
}
LIDAR_SCENES = {
    "nqe_curbs": "15 cm curbs at the road edges and a painted centre line (thesis 6.5 works)",
    "no_curbs": "no curbs: flat grass shoulders, one painted line, glare at shallow beams (6.5 weak case)",
}


def pose(k: int) -> tuple[float, float, float]:
    """(lateral offset of the road centre, heading, curvature) at frame k: a slow weave."""
    return -1.8 + 0.35 * np.sin(k / 11.0), 0.03 * np.sin(k / 17.0), 0.004 * np.sin(k / 29.0)


def scene_road(scene: str, k: int) -> Road:
    off, head, curv = pose(k)
    common = {"offset": off, "heading": head, "curvature": curv, "seed": k}
    if scene == "nqe":
        return two_lane_road(**common)
    if scene == "nqe_shadows":
        return two_lane_road(**common, shadows=3, cracks=12)
    if scene == "plumbrook":
        return two_lane_road(**common, paint=(), margin=0.0)
    if scene == "paved_border":
        return two_lane_road(**common, paint=(), margin=0.0, shoulder=PAVEMENT, shoulder_grain=6.0)
    if scene == "wide":
        return two_lane_road(**common, paint=(), margin=0.0, lane=7.0)
    raise ValueError(f"unknown scene {scene!r}; known: {', '.join(CAMERA_SCENES)}")


def scene_lidar(scene: str) -> LidarRoad:
    if scene == "nqe_curbs":
        return LidarRoad(left=-5.4, right=1.8, curb_height=0.15, paint_x=(-1.8,))
    if scene == "no_curbs":
        return LidarRoad(left=-5.4, right=1.8, curb_height=0.0, paint_x=(-1.8,), shoulder_refl=45,
                         grazing_glare=150.0)
    raise ValueError(f"unknown scene {scene!r}; known: {', '.join(LIDAR_SCENES)}")
