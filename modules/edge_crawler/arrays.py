"""Small numpy helpers for the Edge Crawler's per-frame hot path.

`np.r_[...]` and `np.split` are convenient but cost several microseconds of Python per call
(index-trick parsing; a `swapaxes` view per piece), and the crawler calls them hundreds of times
a frame; these do the same with plain slicing and `concatenate`. Likewise `arr[idx]` on a 2-D
array goes through numpy's general fancy-indexing path, several times slower than `np.take`.
"""

from __future__ import annotations

import numpy as np


def split_rows(arr: np.ndarray, cuts: np.ndarray | list[int]) -> list[np.ndarray]:
    """`np.split(arr, cuts)`: the row ranges between consecutive cut indices, as views."""
    bounds = [0, *np.asarray(cuts, dtype=np.int64).tolist(), len(arr)]
    return [arr[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=False)]


def offsets(lengths: np.ndarray | list[int]) -> np.ndarray:
    """Start index of each of consecutive pieces of `lengths`: `np.r_[0, cumsum(lengths)[:-1]]`."""
    n = np.asarray(lengths, dtype=np.int64)
    out = np.zeros(len(n), np.int64)
    if len(n) > 1:
        np.cumsum(n[:-1], out=out[1:])
    return out


def prepend(value: object, arr: np.ndarray) -> np.ndarray:
    """`np.r_[value, arr]` for a 1-D array and a scalar."""
    return np.concatenate((np.asarray([value], dtype=arr.dtype), arr))


def append(arr: np.ndarray, value: object) -> np.ndarray:
    """`np.r_[arr, value]` for a 1-D array and a scalar."""
    return np.concatenate((arr, np.asarray([value], dtype=arr.dtype)))


def take_rows(arr: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """`arr[idx]` for an integer index array, by `np.take` (the same rows, a fraction of the
    time on the (n, 2) point arrays here)."""
    return np.take(arr, idx, axis=0)
