"""The texture detectors' road seed: working-image pixels of a ground patch (thesis 6.3 seeds
the texture classification on the road ahead; 6.4 does the same beside the vehicle)."""

from __future__ import annotations

import numpy as np

from modules.detect_common.ground import ScaledView


def seed_mask(view: ScaledView, w: int, h: int, patch_xy: np.ndarray) -> np.ndarray:
    """(h, w) mask of the pixels of ground points `patch_xy` (n, 2); when fewer than 5 are in
    view (a camera aimed far out), the 3% of pixels whose ground lies nearest the patch."""
    seed = np.zeros((h, w), bool)
    ij = np.round(view.to_image(patch_xy))
    ij = ij[np.all(np.isfinite(ij), axis=1)].astype(int)
    ij = ij[(ij[:, 0] >= 0) & (ij[:, 0] < w) & (ij[:, 1] >= 0) & (ij[:, 1] < h)]
    seed[ij[:, 1], ij[:, 0]] = True
    if seed.sum() >= 5:
        return seed
    jj, ii = np.mgrid[0:h, 0:w]
    xy = view.to_ground(np.column_stack([ii.ravel(), jj.ravel()]))
    centre = patch_xy.mean(axis=0)
    d = np.hypot(xy[:, 0] - centre[0], xy[:, 1] - centre[1])
    d = np.where(np.isfinite(d), d, np.inf)
    k = max(5, d.size * 3 // 100)
    near = np.zeros(d.size, bool)
    near[np.argpartition(d, k)[:k]] = True
    return (near & np.isfinite(d)).reshape(h, w)


def patch_points(near: float, far: float, half_width: float, centre: np.ndarray | None = None,
                 lateral: float = 0.0) -> np.ndarray:
    """(56, 2) ground points of a seed patch: 8 distances from `near` to `far` m, 7 offsets
    within +-`half_width` m of the line `centre` (x = a y^2 + b y + c; None: straight ahead),
    shifted `lateral` m."""
    yy, xx = np.meshgrid(np.linspace(near, far, 8), np.linspace(-half_width, half_width, 7))
    y = yy.ravel()
    x = xx.ravel() + lateral if centre is None else xx.ravel() + centre[0] * y * y + centre[1] * y + centre[2] + lateral
    return np.column_stack([x, y])
