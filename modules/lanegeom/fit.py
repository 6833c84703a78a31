"""Lane line fits `x = a*y**2 + b*y + c` in the local frame (thesis section 6, Appendix C, A2).

`Fit` is the core's value type; `to_line_fit` / `from_line_fit` convert to and from the bus model
`topics.messages.LineFit`. Coefficient arrays elsewhere in this package are `[..., 3]` arrays
ordered `(a, b, c)`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from topics.messages.lines import LineFit, LineKind, LinePosition

DEFAULT_STEP = 1.0  # m between sampled points, the spacing the thesis uses (9.2)


@dataclass(frozen=True, slots=True)
class Fit:
    """One lane line: coefficients plus what the detectors and tracker carry with it (section 6).

    `strength` is a detector's confidence (0..1) or, inside the Road Tracker, its strength score
    (8.2.1 scales confidence by ten); the converters take the scale.
    """

    a: float
    b: float
    c: float
    valid_length: float = 0.0
    strength: float = 0.0
    sources: frozenset[str] = field(default_factory=frozenset)
    position: LinePosition = LinePosition.UNKNOWN
    start: float = 0.0
    kind: LineKind | None = None

    @property
    def coeffs(self) -> np.ndarray:
        """`[a, b, c]` as a float array."""
        return np.array([self.a, self.b, self.c], dtype=float)

    def with_coeffs(self, coeffs: Iterable[float]) -> Fit:
        a, b, c = (float(v) for v in coeffs)
        return replace(self, a=a, b=b, c=c)

    def x_at(self, y: np.ndarray | float) -> np.ndarray:
        """Lateral position x at distance(s) ahead y."""
        return evaluate(self.coeffs, y)

    def heading_at(self, y: np.ndarray | float) -> np.ndarray:
        """Heading of the line at y, radians clockwise from +y (Appendix C)."""
        return np.arctan(2.0 * self.a * np.asarray(y, dtype=float) + self.b)

    def sample(self, length: float | None = None, step: float = DEFAULT_STEP, y0: float = 0.0) -> np.ndarray:
        """Points `(n, 2)` of `(x, y)` from y0 out to `length` (default: the valid length)."""
        return sample_points(self.coeffs, self.valid_length if length is None else length, step, y0)

    def shifted(self, dx: float) -> Fit:
        """The same line moved dx to the right (+) or left (-): only c changes (Appendix C)."""
        return replace(self, c=self.c + dx)


def evaluate(coeffs: np.ndarray, y: np.ndarray | float) -> np.ndarray:
    """x of fit(s) `coeffs [..., 3]` at y; broadcasts `coeffs[..., None]` against y if needed."""
    c = np.asarray(coeffs, dtype=float)
    y = np.asarray(y, dtype=float)
    return (c[..., 0] * y + c[..., 1]) * y + c[..., 2]


def sample_points(coeffs: np.ndarray, length: float, step: float = DEFAULT_STEP, y0: float = 0.0) -> np.ndarray:
    """`(n, 2)` points along one fit from y0 to `length`, both ends included, about `step` apart."""
    if step <= 0:
        raise ValueError(f"step must be > 0, got {step}")
    n = max(2, int(np.ceil((length - y0) / step)) + 1)
    y = np.linspace(y0, length, n) if length > y0 else np.array([y0, y0 + step])
    return np.column_stack([evaluate(coeffs, y), y])


def polyfit_xy(
    x: np.ndarray, y: np.ndarray, order: int = 2, weights: np.ndarray | None = None
) -> np.ndarray:
    """Weighted least-squares fit of x as a polynomial in y (Appendix A2); returns `[a, b, c]`.

    A 1st-order fit returns a = 0. `weights` multiply the squared residuals. Raises ValueError when
    there are fewer distinct y values than coefficients.
    """
    if order not in (1, 2):
        raise ValueError(f"order must be 1 or 2, got {order}")
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y differ in length: {x.size} vs {y.size}")
    if np.unique(y).size < order + 1:
        raise ValueError(f"a fit of order {order} needs {order + 1} distinct y values, got {np.unique(y).size}")
    # Centre and scale y so the normal equations stay well conditioned at 40 m and beyond.
    mid = 0.5 * (y.max() + y.min())
    half = max(0.5 * (y.max() - y.min()), 1e-12)
    t = (y - mid) / half
    design = np.vander(t, order + 1)
    sw = np.ones_like(x) if weights is None else np.sqrt(np.asarray(weights, dtype=float).ravel())
    sol, *_ = np.linalg.lstsq(design * sw[:, None], x * sw, rcond=None)
    p = np.zeros(3)
    p[3 - (order + 1):] = sol  # coefficients in t, highest power first
    return _unscale(p, mid, half)


def _unscale(p_t: np.ndarray, mid: float, half: float) -> np.ndarray:
    """Coefficients in t = (y - mid)/half back to coefficients in y."""
    A, B, C = p_t
    a = A / half**2
    b = B / half - 2.0 * A * mid / half**2
    c = C - B * mid / half + A * mid**2 / half**2
    return np.array([a, b, c])


def refit(fit: Fit, points: np.ndarray, order: int = 2, weights: np.ndarray | None = None) -> Fit:
    """`fit` with coefficients fitted to `(n, 2)` points `(x, y)`; other fields kept (A2)."""
    pts = np.asarray(points, dtype=float)
    return fit.with_coeffs(polyfit_xy(pts[:, 0], pts[:, 1], order, weights))


def fit_points(points: np.ndarray, order: int = 2, weights: np.ndarray | None = None, **fields) -> Fit:
    """A new `Fit` through `(n, 2)` points `(x, y)`; `fields` fill the other Fit fields."""
    pts = np.asarray(points, dtype=float)
    a, b, c = polyfit_xy(pts[:, 0], pts[:, 1], order, weights)
    return Fit(a=float(a), b=float(b), c=float(c), **fields)


def stack_coeffs(fits: Iterable[Fit]) -> np.ndarray:
    """`(n, 3)` coefficient array of several fits (for the vectorized A1 and merges)."""
    rows = [f.coeffs for f in fits]
    return np.array(rows, dtype=float).reshape(len(rows), 3)


def from_line_fit(msg: LineFit, strength_scale: float = 1.0) -> Fit:
    """A `Fit` from the bus model; strength = confidence * strength_scale (10 in the tracker)."""
    sources = frozenset(s for s in msg.source.split("+") if s)
    return Fit(
        a=msg.a, b=msg.b, c=msg.c, valid_length=msg.valid_length,
        strength=msg.confidence * strength_scale, sources=sources,
        position=msg.position, start=msg.start, kind=msg.kind,
    )


def to_line_fit(fit: Fit, strength_scale: float = 1.0) -> LineFit:
    """The bus model of a `Fit`; confidence = strength / strength_scale clipped to 0..1."""
    conf = float(np.clip(fit.strength / strength_scale, 0.0, 1.0))
    return LineFit(
        a=fit.a, b=fit.b, c=fit.c, confidence=conf, valid_length=max(0.0, fit.valid_length),
        start=fit.start, position=fit.position, source="+".join(sorted(fit.sources)), kind=fit.kind,
    )
