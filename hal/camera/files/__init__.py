"""Recorded cameras: video files (`file:`) and image folders (`images:`), with real timing."""
