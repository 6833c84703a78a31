"""Row ends of the Texture Road Detector: where each lies, and what lies beyond (thesis 6.3).

Both are our additions to 6.3, which says only that the rows grow "until boundaries in the
texture classified image are reached".

Placement. The local-variance window reads road next to a boundary as rough, so the mask ends
inside the road, by how much depending on how much rougher the outside is than the road: a
fixed shift cannot suit every shoulder. Each end is put where the row's linear texture crosses
halfway from the road's level (the row's road run) to the outside's (just past the window's
reach), counted as an area (detect_common.refine: a window straddling a step averages the two
sides, so that crossing is the step whatever the two levels), then moved out by a fixed
`outset` for what remains: hal.sim's overgrown edges, where grass tufts inside the visible
pavement edge read rough before half the ground is grass.

Contrast. Grass and brush read 1-2 log units rougher than the road; the band along a painted
line, a curb or a barrier 3-4 (a step of tens of grey levels inside the window). There the
thesis says the detector is weak ("a good job finding road edges when curbs and painted lines
are not present"): its ends lie off the paint by part of a window, on whichever side the mask
happens to stop. So a side whose ends border something far rougher than ground loses
confidence. At the other extreme, a side whose ends border ground hardly rougher than the road
(hal.sim beachwood's cracked, gravelly road against its grass: 0.3-1.2 half a window out,
against plumbrook's 1.0-3.4) has no texture boundary to speak of: the thesis's other weak case
("performs poorly when the road surface has large cracks or surface changes"), so it loses
confidence too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from modules.detect_common.refine import refine_ends

# A row end: (pixel-edge column, row, first road column of the row's run, last road column).
End = tuple[float, int, int, int]


@dataclass(frozen=True, slots=True)
class SideEnds:
    """One side's row ends and the texture levels about them (log1p texture, medians of `probe`
    px): `road` the mean over the row's road run, `outside` from
    half a window beyond it, `beyond` from a whole window beyond it."""

    edges: np.ndarray
    rows: np.ndarray
    outward: int
    road: np.ndarray
    outside: np.ndarray
    beyond: np.ndarray


def measure_ends(ends: list[End], tex: np.ndarray, outward: int, window: int, probe: int) -> SideEnds:
    """The levels about one side's ends; `outward` -1 for the left side, +1 for the right."""
    e = np.array(ends, float).reshape(-1, 4)
    edges, rows = e[:, 0], e[:, 1].astype(int)
    t = tex[rows]
    # The road's level: the mean over the row's road run (cumulative sums, one pass for all rows).
    csum = np.concatenate([np.zeros((len(rows), 1)), np.cumsum(t, axis=1)], axis=1)
    lo, hi = e[:, 2].astype(int), e[:, 3].astype(int)
    road = (csum[np.arange(len(rows)), hi + 1] - csum[np.arange(len(rows)), lo]) / np.maximum(hi - lo + 1, 1)
    outside = _levels(t, edges, outward, window // 2, probe)
    beyond = _levels(t, edges, outward, window, probe)
    return SideEnds(edges, rows, outward, road, outside, beyond)


def place_ends(m: SideEnds, tex: np.ndarray, refine: int, outset: float) -> np.ndarray:
    """(n, 2) working-pixel (column, row) of the ends. refine: px either side searched for the
    halfway crossing of the linear texture (0: the mask's end). outset: px each end then moves out."""
    cols = m.edges
    if refine > 0 and len(cols):
        cols = refine_ends(np.expm1(tex[m.rows]), cols, np.full(len(cols), float(m.outward)), np.expm1(m.road),
                           np.expm1(m.outside), refine)
    return np.column_stack([cols + m.outward * outset, m.rows])


def beyond_contrast(m: SideEnds) -> float:
    """How much rougher the ground a whole window beyond the ends reads (see `_contrast`)."""
    return _contrast(m, m.beyond)


def outside_contrast(m: SideEnds) -> float:
    """How much rougher the ground half a window beyond the ends reads (see `_contrast`)."""
    return _contrast(m, m.outside)


def _contrast(m: SideEnds, level: np.ndarray) -> float:
    """Median over the ends of `level` (log texture beyond each end) less the road beside it;
    NaN without ends."""
    return float(np.median(level - m.road)) if len(m.edges) else float("nan")


def weak_boundary_factor(contrast: float, zero: float, full: float) -> float:
    """0 up to a contrast of `zero`, rising linearly to 1 at `full` (NaN, or full <= zero: 1)."""
    return 1.0 if full <= zero else _ramp(contrast, zero, full)


def confidence_factor(contrast: float, full: float, zero: float) -> float:
    """1 up to a contrast of `full`, falling linearly to 0 at `zero` (NaN, or zero <= full: 1)."""
    return 1.0 if zero <= full else _ramp(contrast, zero, full)


def _ramp(contrast: float, zero: float, full: float) -> float:
    """0 at `zero`, 1 at `full`, linear between and clamped beyond, either way round; NaN: 1."""
    if not np.isfinite(contrast):
        return 1.0
    return float(np.clip((contrast - zero) / (full - zero), 0.0, 1.0))


def _levels(rows: np.ndarray, edges: np.ndarray, step: int, gap: int, n: int) -> np.ndarray:
    """Median of each row's `n` px starting `gap` px past its pixel edge in direction `step`,
    clipped to the image."""
    start = np.round(edges + step * (0.5 + gap)).astype(int)
    idx = start[:, None] + step * np.arange(n)[None, :]
    idx = np.clip(idx, 0, rows.shape[1] - 1)
    return np.median(rows[np.arange(len(edges))[:, None], idx], axis=1)
