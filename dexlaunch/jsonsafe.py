"""Strict JSON for `--json` output: non-finite floats (also inside numpy arrays) become null.

`json.dumps` writes NaN and Infinity by default, which no JSON parser accepts; `dumps` here is
called with `allow_nan=False`, so a value it did not clean raises instead of printing bad JSON.
"""

from __future__ import annotations

import math
from typing import Any


def clean(value: Any) -> Any:
    """`value` with every NaN/infinite float replaced by None; arrays and numpy scalars as lists
    and Python numbers; dict keys as strings."""
    import numpy as np

    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.ndarray):
        return clean(value.tolist())
    if isinstance(value, np.generic):
        return clean(value.item())
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    return value


def dumps(value: Any) -> str:
    """One line of valid JSON; objects JSON does not know are written as their str()."""
    import json

    return json.dumps(clean(value), default=str, allow_nan=False)
