"""Endpoint filtering: drop row endpoints inconsistent with their neighbours (thesis 6.2)."""

from __future__ import annotations

import numpy as np


def consistent_endpoints(x: np.ndarray, window: int = 5, max_jump: float = 0.5) -> np.ndarray:
    """Mask of endpoints (ordered by row) whose x lies within `max_jump` m of the running
    median of `window` neighbours; NaN entries are never kept."""
    x = np.asarray(x, dtype=float)
    ok = np.isfinite(x)
    if ok.sum() < 3:
        return ok
    idx = np.flatnonzero(ok)
    vals = x[idx]
    half = max(1, window // 2)
    pad = np.pad(vals, half, mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(pad, 2 * half + 1)
    med = np.median(windows, axis=1)
    keep = np.zeros_like(ok)
    keep[idx] = np.abs(vals - med) <= max_jump
    return keep
