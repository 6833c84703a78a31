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


def test_an_end_near_the_border_or_without_contrast_keeps_its_place() -> None:
    prof = _step_rows(3.2, rows=2)
    # The span would leave the image (columns -1..4), and the second row has no contrast.
    got = refine_ends(prof, np.array([1.5, 9.5]), np.ones(2), np.zeros(2), np.array([40.0, 0.0]), radius=3)
    assert np.array_equal(got, [1.5, 9.5])


def test_a_tuft_inside_the_road_does_not_pull_the_end_in() -> None:
    prof = _step_rows(12.3, rows=1)
    prof[0, 11] = 40.0  # one grass pixel just inside the edge pixel
    got = refine_ends(prof, np.array([14.5]), np.ones(1), np.zeros(1), np.full(1, 40.0), radius=4)
    # The area counts the tuft as one pixel lost (12.3 - 1); a first crossing would stop at 10.5.
    assert abs(got[0] - 11.3) < 0.1
