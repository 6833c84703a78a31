"""The error plot of a scored run, after thesis Figure 28: lateral error in lane widths over
time, with dashed lines at +-(half a lane - half the vehicle), the limit of staying in lane."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from hal.sim.evaluate import Score

W, H = 900, 420
LEFT, RIGHT, TOP, BOTTOM = 80, 20, 40, 60


def plot_score(score: Score, title: str = "") -> NDArray[np.uint8]:
    img = np.full((H, W, 3), 255, np.uint8)
    x0, x1, y0, y1 = LEFT, W - RIGHT, TOP, H - BOTTOM
    e = score.error_lanes
    thr = score.threshold_lanes
    t_max = max(float(score.t[-1]), 1e-3)
    lim = max(0.6, float(np.ceil(np.max(np.abs(e)) * 5) / 5) if len(e) else 0.6)

    def px(t: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.int32]:
        x = x0 + (np.asarray(t) / t_max) * (x1 - x0)
        y = (y0 + y1) / 2 - np.asarray(v) / lim * (y1 - y0) / 2
        return np.column_stack([x, y]).round().astype(np.int32)

    font = cv2.FONT_HERSHEY_SIMPLEX
    grey, black = (200, 200, 200), (0, 0, 0)
    for v in np.linspace(-lim, lim, 5):
        y = int(px(np.array([0.0]), np.array([v]))[0, 1])
        cv2.line(img, (x0, y), (x1, y), grey, 1)
        cv2.putText(img, f"{v:+.2f}", (8, y + 4), font, 0.45, black, 1, cv2.LINE_AA)
    for k in range(6):
        t = t_max * k / 5
        x = int(px(np.array([t]), np.array([0.0]))[0, 0])
        cv2.line(img, (x, y0), (x, y1), grey, 1)
        cv2.putText(img, f"{t:.0f}", (x - 10, y1 + 18), font, 0.45, black, 1, cv2.LINE_AA)
    for sign in (-1, 1):  # the in-lane limit, dashed
        y = int(px(np.array([0.0]), np.array([sign * thr]))[0, 1])
        for x in range(x0, x1, 14):
            cv2.line(img, (x, y), (min(x + 7, x1), y), (0, 200, 230), 2)
    cv2.rectangle(img, (x0, y0), (x1, y1), black, 1)
    if len(e) > 1:
        cv2.polylines(img, [px(score.t, e)], False, (30, 30, 220), 2, cv2.LINE_AA)
    cv2.putText(img, "time, s", ((x0 + x1) // 2 - 25, H - 20), font, 0.5, black, 1, cv2.LINE_AA)
    cv2.putText(img, "lateral error, lane widths (+ right)", (x0, y0 - 22), font, 0.5, black, 1, cv2.LINE_AA)
    head = f"{title}  in lane {100 * score.fraction_in_lane:.0f}% of the time, mean |error| {score.mean_abs_error_m:.2f} m"
    cv2.putText(img, head, (x0, y0 - 6), font, 0.45, (30, 30, 220), 1, cv2.LINE_AA)
    return img
