"""A region detector's own road centre carried from frame to frame (thesis 6.2, 6.3).

The thesis draws Color Roadbed's training line "at the location of the last road centerline
reported in the final output of the entire lane detection system" (6.2), and seeds the Texture
detector on the road the same way (6.3): that is the Road Tracker's `RoadContext.centerline`.
Without it (no tracker running, or a detector used alone) a detector can use its own last result
instead: the centre between its last left and right fits. At 10 Hz the road moves little in the
vehicle frame between two frames, so the fits may be used as they are; a caller that knows the
vehicle's motion between frames (`move`) carries them into the new vehicle frame. Without a
recent, confident result the centre falls back to straight ahead.

Stateful but pure: the caller passes each frame's fits in order (no clock); `reset()` forgets.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from pydantic import Field

from modules.lanegeom import Fit
from topics.messages.lines import LinePosition, RoadContext
from topics.runtime import FiniteParams

_LEFT = (LinePosition.LEFT, LinePosition.LEFT_CURB)
_RIGHT = (LinePosition.RIGHT, LinePosition.RIGHT_CURB)
STRAIGHT = np.zeros(3)


class TrackParams(FiniteParams):
    """The tracking parameters every region detector that carries its own centre shares."""

    track_age: int = Field(2, ge=0, description="frames its own last edges stand in for the context's centreline "
                           "(training line, window centre, seed patch, row start); 0 = straight ahead without "
                           "a context")
    track_confidence: float = Field(0.3, ge=0, le=1, description="own fits weaker than this are not tracked")
    track_lone_shift: float = Field(0.0, ge=0, le=1, description="share of the road width a lone tracked edge is "
                                    "moved inwards for the centre; 0 = only a left-right pair is used")


@dataclass(slots=True)
class _Side:
    fit: Fit | None = None
    age: int = 0  # frames since it was last seen


@dataclass(slots=True)
class CentreTrack:
    """The last confident left and right road edges and the centre they imply.

    `max_age`: frames a side is kept after it was last seen (0 = tracking off). `min_confidence`:
    weaker fits are not tracked. `check_y`: where the two sides' spacing is checked against the
    expected road width (a pair closer than `min_share` or wider than `max_share` of it is not the
    road's two edges: only the stronger one is used). A lone edge is moved `lone_shift` of the
    road width inwards for the centre (0 = a lone edge is not used).
    """

    max_age: int = 2
    min_confidence: float = 0.3
    check_y: float = 10.0
    min_share: float = 0.4
    max_share: float = 2.0
    lone_shift: float = 0.0
    left: _Side = field(default_factory=_Side)
    right: _Side = field(default_factory=_Side)

    @classmethod
    def from_params(cls, p: TrackParams) -> CentreTrack:
        return cls(p.track_age, p.track_confidence, lone_shift=p.track_lone_shift)

    def update(self, fits: list[Fit]) -> None:
        """Take this frame's fits: the most confident one per side above `min_confidence`."""
        for side, positions in ((self.left, _LEFT), (self.right, _RIGHT)):
            best = max((f for f in fits if f.position in positions and f.strength >= self.min_confidence),
                       key=lambda f: f.strength, default=None)
            if best is not None:
                side.fit, side.age = best, 0
            elif side.fit is not None:
                side.age += 1
                if side.age > self.max_age:
                    side.fit = None

    def move(self, dx: float, dy: float, turn: float) -> None:
        """Carry the kept edges into the vehicle's new frame: it now stands at (dx, dy) m of the
        old frame (x right, y forward) and has turned `turn` rad to the right."""
        fwd = np.array([np.sin(turn), np.cos(turn)])
        right = np.array([np.cos(turn), -np.sin(turn)])
        for side in (self.left, self.right):
            f = side.fit
            if f is None:
                continue
            y = np.linspace(max(f.start, 1.0), max(f.valid_length, f.start + 5.0), 20)
            d = np.column_stack([f.x_at(y), y]) - np.array([dx, dy])
            x2, y2 = d @ right, d @ fwd
            side.fit = replace(f.with_coeffs(np.polyfit(y2, x2, 2)), start=float(y2.min()),
                               valid_length=float(y2.max()))

    def reset(self) -> None:
        self.left, self.right = _Side(), _Side()

    def centre(self, ctx: RoadContext | None, road_width: float) -> np.ndarray:
        """[a, b, c] of the road centre: the context's centreline if it has one, else our own
        last edges (both: their mean; one: it moved half the road width inwards), else straight."""
        if ctx is not None and ctx.centerline is not None:
            c = ctx.centerline
            return np.array([c.a, c.b, c.c])
        if self.max_age <= 0:
            return STRAIGHT.copy()
        lf, rf = self.left.fit, self.right.fit
        if lf is not None and rf is not None:
            gap = float(np.polyval(rf.coeffs - lf.coeffs, self.check_y))
            if self.min_share * road_width <= gap <= self.max_share * road_width:
                return (lf.coeffs + rf.coeffs) / 2.0
            lf, rf = (lf, None) if lf.strength >= rf.strength else (None, rf)
        half = np.array([0.0, 0.0, road_width * self.lone_shift])
        if self.lone_shift <= 0:
            return STRAIGHT.copy()
        if lf is not None:
            return lf.coeffs + half
        if rf is not None:
            return rf.coeffs - half
        return STRAIGHT.copy()
