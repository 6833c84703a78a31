"""Shared lane geometry (thesis Appendices A, B, C): fits, A1-A5, frames, camera and LIDAR models.

Pure numpy (OpenCV only inside the calibration routines that need it); never imports `hal`.
See docs/lanegeom.md for the API overview.
"""

from modules.lanegeom.calibration_io import CalibrationError, load_calibration, save_calibration
from modules.lanegeom.camera import CameraCalibration, Intrinsics, PinholeCamera
from modules.lanegeom.difference import difference_matrix, fit_difference
from modules.lanegeom.divergence import divergence_index, path_headings
from modules.lanegeom.fit import (
    Fit,
    evaluate,
    fit_points,
    from_line_fit,
    polyfit_xy,
    refit,
    sample_points,
    stack_coeffs,
    to_line_fit,
)
from modules.lanegeom.frames import LocalFrame, local_to_world, pose_change, world_to_local
from modules.lanegeom.lidar import LidarCalibration, pitch_to_meet_ground
from modules.lanegeom.merge import MergeParams, MergeResult, merge_fits
from modules.lanegeom.pose import PoseChange, apply_to_fit, apply_to_points
from modules.lanegeom.ransac import RansacCandidate, RansacParams, ransac_fit
from modules.lanegeom.rotation import Mount

__all__ = [
    "CalibrationError", "CameraCalibration", "Fit", "Intrinsics", "LidarCalibration", "LocalFrame",
    "MergeParams", "MergeResult", "Mount", "PinholeCamera", "PoseChange", "RansacCandidate",
    "RansacParams", "apply_to_fit", "apply_to_points", "difference_matrix", "divergence_index",
    "evaluate", "fit_difference", "fit_points", "from_line_fit", "load_calibration",
    "local_to_world", "merge_fits", "path_headings", "pitch_to_meet_ground", "polyfit_xy",
    "pose_change", "ransac_fit", "refit", "sample_points", "save_calibration", "stack_coeffs",
    "to_line_fit", "world_to_local",
]
