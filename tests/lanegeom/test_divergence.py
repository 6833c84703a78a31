"""A5 path divergence."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from modules.lanegeom.divergence import divergence_index, path_headings


def _path(headings_rad):
    steps = np.column_stack([np.sin(headings_rad), np.cos(headings_rad)])
    return np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])


@settings(max_examples=100, deadline=None)
@given(st.integers(8, 50), st.floats(15.0, 60.0), st.sampled_from([-1, 1]), st.integers(3, 7), st.integers(0, 2**32 - 1))
def test_finds_a_planted_divergence_within_two_points(k, turn_deg, sign, window, seed):
    rng = np.random.default_rng(seed)
    n = 60
    base = np.cumsum(rng.normal(0.0, np.radians(0.5), n))  # a gently wandering map path
    sensor = base + np.where(np.arange(n) >= k, sign * np.radians(turn_deg), 0.0) + rng.normal(0, np.radians(0.3), n)
    idx = divergence_index(_path(base), _path(sensor), threshold=np.radians(turn_deg) / 2, window=window)
    assert idx is not None and abs(idx - k) <= 2


def test_none_when_the_paths_agree_and_headings_wrap():
    h = np.radians(np.linspace(170, 190, 30))  # crosses +-180 deg
    assert divergence_index(_path(h), _path(h + 1e-3), threshold=0.1) is None
    assert np.all(np.abs(path_headings(_path(np.zeros(3)))) < 1e-12)
    assert divergence_index(np.zeros((1, 2)), np.zeros((1, 2)), 0.1) is None
