"""Side Camera Road Detector (thesis 6.4): the texture method on a side camera, one fit."""

from modules.side_camera.core import SideCamera, SideCameraParams

__all__ = ["SideCamera", "SideCameraParams"]
