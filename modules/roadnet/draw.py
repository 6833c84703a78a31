"""Render a road graph to a BGR image: lanes, waypoints, exits, stops, checkpoints, zones and a
scale bar (a picture of the map the Global Mapper holds, thesis 9.1 Figure 17). Pure: returns
the array; the caller writes it.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from modules.roadnet.graph import RoadGraph

_BG = (255, 255, 255)
_LANE_BAND = (215, 215, 215)
_CENTRE = (150, 80, 20)
_WAYPOINT = (40, 40, 40)
_EXIT = (0, 140, 255)
_STOP = (0, 0, 220)
_CHECK = (0, 150, 0)
_ZONE = (200, 235, 200)
_ZONE_EDGE = (60, 140, 60)
_TEXT = (0, 0, 0)
_FONT = cv2.FONT_HERSHEY_SIMPLEX


#: Height of the strip under the map that holds the scale bar and the legend, px.
_FOOTER = 110


class _View:
    """Metres east/north to pixels, north up, with a footer strip below the map."""

    def __init__(self, lo: NDArray, hi: NDArray, width: int, margin: int) -> None:
        span = np.maximum(hi - lo, 1.0)
        self.scale = (width - 2 * margin) / span[0]
        map_h = int(np.ceil(span[1] * self.scale))
        if map_h > 2 * width:  # a tall course: fit the height instead
            self.scale = (2 * width - 2 * margin) / span[1]
            map_h = 2 * width - 2 * margin
        self.height = map_h + 2 * margin + _FOOTER
        self.width, self.lo, self.margin = width, lo, margin

    def px(self, en: NDArray) -> NDArray[np.int32]:
        en = np.atleast_2d(en)
        x = self.margin + (en[:, 0] - self.lo[0]) * self.scale
        y = self.height - _FOOTER - self.margin - (en[:, 1] - self.lo[1]) * self.scale
        return np.round(np.stack([x, y], axis=1)).astype(np.int32)


def _label(img: NDArray, text: str, at: NDArray, color: tuple[int, int, int], size: float = 0.4) -> None:
    x, y = int(at[0]) + 4, int(at[1]) - 4
    cv2.putText(img, text, (x, y), _FONT, size, _BG, 3, cv2.LINE_AA)
    cv2.putText(img, text, (x, y), _FONT, size, color, 1, cv2.LINE_AA)


def _scale_bar(img: NDArray, view: _View) -> None:
    target = view.width / 5 / view.scale  # about a fifth of the picture
    length = max(v for v in (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000) if v <= max(target, 1))
    x0, y0 = view.margin, view.height - _FOOTER // 2
    x1 = x0 + int(round(length * view.scale))
    cv2.rectangle(img, (x0, y0 - 4), (x1, y0), _TEXT, -1)
    cv2.putText(img, f"{length} m", (x0, y0 - 8), _FONT, 0.5, _TEXT, 1, cv2.LINE_AA)
    nx, ny = view.width - view.margin // 2, view.margin
    cv2.arrowedLine(img, (nx, ny + 30), (nx, ny), _TEXT, 2, tipLength=0.3)
    cv2.putText(img, "N", (nx - 5, ny + 48), _FONT, 0.5, _TEXT, 1, cv2.LINE_AA)


def draw_graph(graph: RoadGraph, width: int = 1600, labels: bool = True) -> NDArray[np.uint8]:
    """The whole network as a (H, width, 3) uint8 BGR image."""
    lo, hi = graph.bounds()
    margin = max(40, width // 25)
    view = _View(lo - 5.0, hi + 5.0, width, margin)
    img = np.full((view.height, view.width, 3), _BG, np.uint8)
    rndf = graph.rndf
    for z in rndf.zones:
        if z.perimeter and z.perimeter.points:
            poly = view.px(np.vstack([graph.points_en[p.id] for p in z.perimeter.points]))
            cv2.fillPoly(img, [poly], _ZONE)
            cv2.polylines(img, [poly], True, _ZONE_EDGE, 1, cv2.LINE_AA)
            if labels:
                _label(img, f"zone {z.id} {z.name}", poly.min(axis=0), _ZONE_EDGE, 0.45)
        for s in z.spots:
            if len(s.points) == 2:
                a, b = (view.px(graph.points_en[p.id])[0] for p in s.points)
                cv2.line(img, tuple(a), tuple(b), _ZONE_EDGE, 2, cv2.LINE_AA)
    for g in graph.lanes.values():
        band = max(1, int(round(g.width_m * view.scale)))
        cv2.polylines(img, [view.px(g.curve.points)], False, _LANE_BAND, band, cv2.LINE_AA)
    for g in graph.lanes.values():
        pts = view.px(g.curve.points)
        cv2.polylines(img, [pts], False, _CENTRE, 1, cv2.LINE_AA)
        if len(pts) >= 2:  # direction of travel at the lane's end
            tail = view.px(g.curve.at(max(0.0, g.length - 14 / view.scale)))[0]
            cv2.arrowedLine(img, tuple(tail), tuple(pts[-1]), _CENTRE, 1, cv2.LINE_AA, tipLength=0.4)
        if labels:
            _label(img, str(g.id), view.px(g.curve.at(g.length / 2))[0], _CENTRE)
    for e in rndf.exits:
        a = view.px(graph.points_en[e.start])[0]
        b = view.px(graph.points_en[e.end])[0]
        cv2.arrowedLine(img, tuple(a), tuple(b), _EXIT, 1, cv2.LINE_AA, tipLength=0.15)
    for en in graph.points_en.values():
        cv2.circle(img, tuple(view.px(en)[0]), 2, _WAYPOINT, -1, cv2.LINE_AA)
    for wid in rndf.stops:
        cv2.circle(img, tuple(view.px(graph.points_en[wid])[0]), 5, _STOP, 2, cv2.LINE_AA)
    for cp in rndf.checkpoints:
        at = view.px(graph.points_en[cp.waypoint])[0]
        cv2.drawMarker(img, tuple(at), _CHECK, cv2.MARKER_DIAMOND, 10, 2)
        if labels:
            _label(img, f"CP{cp.number}", at, _CHECK, 0.45)
    _legend(img)
    cv2.putText(img, rndf.name, (margin, margin // 2 + 6), _FONT, 0.6, _TEXT, 1, cv2.LINE_AA)
    _scale_bar(img, view)
    return img


def _legend(img: NDArray) -> None:
    x, y = img.shape[1] - 170, img.shape[0] - _FOOTER + 14
    cv2.rectangle(img, (x - 8, y - 14), (img.shape[1] - 6, y + 88), _BG, -1)
    cv2.rectangle(img, (x - 8, y - 14), (img.shape[1] - 6, y + 88), _TEXT, 1)
    items = [("lane centreline", _CENTRE), ("exit", _EXIT), ("stop", _STOP), ("checkpoint", _CHECK),
             ("zone", _ZONE_EDGE)]
    for i, (name, color) in enumerate(items):
        yy = y + 18 * i
        cv2.line(img, (x, yy), (x + 20, yy), color, 3)
        cv2.putText(img, name, (x + 26, yy + 4), _FONT, 0.4, _TEXT, 1, cv2.LINE_AA)
