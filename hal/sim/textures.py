"""Periodic noise tiles: surface texture that stays the same wherever a raster is cut from it.

Filtered white noise through the FFT is periodic by construction, so indexing a tile by world
cell number modulo its size gives a seamless, deterministic texture over any area.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

TILE = 1024


def noise_tile(seed: int, low_cells: float, high_cells: float, size: int = TILE) -> NDArray[np.float32]:
    """A (size, size) float32 tile with unit standard deviation whose features are between
    `low_cells` and `high_cells` cells across (a band-pass of white noise)."""
    rng = np.random.default_rng(seed)
    white = rng.standard_normal((size, size))
    f = np.fft.fftfreq(size)
    r = np.hypot(f[:, None], f[None, :])
    with np.errstate(divide="ignore"):
        wl = np.where(r > 0, 1.0 / r, np.inf)
    band = np.exp(-((np.log(wl / np.sqrt(low_cells * high_cells))) / np.log(high_cells / low_cells + 1.0)) ** 2)
    band[0, 0] = 0.0
    tile = np.real(np.fft.ifft2(np.fft.fft2(white) * band))
    return (tile / max(float(tile.std()), 1e-9)).astype(np.float32)


def sample_tile(tile: NDArray[np.float32], rows: NDArray[np.int64], cols: NDArray[np.int64]) -> NDArray[np.float32]:
    """tile[rows mod n, cols mod n] on the grid rows x cols."""
    n = tile.shape[0]
    return tile[np.ix_(rows % n, cols % n)]


def cobble_tile(seed: int, cell_m: float, size: int = 256) -> NDArray[np.float32]:
    """A periodic tile of cobblestones (-1 in the joints, about +-0.5 on the stones)."""
    import cv2

    rng = np.random.default_rng(seed)
    tile = np.full((size, size), -1.0, np.float32)
    stone = max(3, int(round(0.12 / cell_m)))
    for r in range(0, size, stone):
        shift = (r // stone) % 2 * stone // 2
        for c in range(-stone, size + stone, stone):
            x0, y0 = c + shift, r
            val = float(rng.uniform(-0.6, 0.6))
            cv2.rectangle(tile, (x0 % size, y0), ((x0 % size) + stone - 2, y0 + stone - 2), val, -1)
    return tile
