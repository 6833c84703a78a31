"""UVC/V4L2 cameras through OpenCV's CAP_V4L2 (thesis 4.2's cameras, as teams buy them today)."""
