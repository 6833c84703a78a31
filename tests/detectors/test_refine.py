"""Sub-pixel placement of row boundaries (modules/detect_common/refine.py)."""

from __future__ import annotations

import numpy as np

from modules.detect_common.refine import refine_ends


def _step_rows(edge: float, w: int = 30, rows: int = 3) -> np.ndarray:
    """Rows low (0) left of `edge` and high (40) right of it, area-sampled like INTER_AREA."""
    cols = np.arange(w)
    inside = np.clip(edge - (cols - 0.5), 0.0, 1.0)  # share of each pixel left of the edge
    return np.tile(40.0 * (1.0 - inside), (rows, 1))


def test_a_window_end_two_pixels_off_moves_to_the_true_edge() -> None:
    prof = _step_rows(12.3)
    ends = np.full(3, 14.5)  # the window's right end, 2 px out on the high side
    got = refine_ends(prof, ends, np.ones(3), np.zeros(3), np.full(3, 40.0), radius=3)
    assert np.allclose(got, 12.3, atol=0.1)  # linear between pixel centres: within 1/10 px


def test_left_ends_refine_outward_to_the_left() -> None:
    prof = _step_rows(7.6)[:, ::-1].copy()  # high on the left now; edge at 29 - 7.6 = 21.4
    got = refine_ends(prof, np.full(3, 20.5), -np.ones(3), np.zeros(3), np.full(3, 40.0), radius=3)
    assert np.allclose(got, 21.4, atol=0.05)


def test_no_crossing_within_the_radius_keeps_the_end() -> None:
    prof = np.zeros((2, 20))
    got = refine_ends(prof, np.array([5.5, 9.5]), np.ones(2), np.zeros(2), np.full(2, 40.0), radius=3)
    assert np.array_equal(got, [5.5, 9.5])
