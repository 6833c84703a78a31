"""What one detector run produced: the fits kept plus what the overlay draws (thesis 6, 7)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from modules.lanegeom import Fit, to_line_fit
from topics.messages.lines import LineFit, LineReport


@dataclass(slots=True)
class Rejected:
    """A candidate a filter removed: which filter, and its fit if it got one."""

    stage: str
    pixels: np.ndarray  # (n, 2) full-resolution image points of the curve or endpoints
    fit: Fit | None = None


@dataclass(slots=True)
class Detection:
    """One frame's (or scan's) result. Pixel arrays are in full-resolution image coordinates."""

    fits: list[Fit] = field(default_factory=list)
    curves: list[np.ndarray] = field(default_factory=list)  # raw curves / scan lines found
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # edge points (pixels)
    rejected: list[Rejected] = field(default_factory=list)

    def line_fits(self, source: str) -> list[LineFit]:
        """The kept fits in the bus format, each tagged with the detector name."""
        out = []
        for f in self.fits:
            msg = to_line_fit(f)
            msg.source = source
            out.append(msg)
        return out

    def report(self, stamp: int, source: str, camera: str) -> LineReport:
        return LineReport(stamp=stamp, source=source, camera=camera, fits=self.line_fits(source))

    def counts(self) -> dict[str, int]:
        """How many candidates each filter removed (for the CLI and the docs)."""
        out: dict[str, int] = {}
        for r in self.rejected:
            out[r.stage] = out.get(r.stage, 0) + 1
        return out
