"""Hypothesis strategies that build any bus message from its pydantic fields."""

from __future__ import annotations

import types
import typing
from enum import Enum

import annotated_types as at
import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from pydantic import BaseModel, PlainValidator

from topics.messages import CHANNELS, CameraFrame, LidarScan, PixelEncoding

FLOAT = dict(allow_nan=False, allow_infinity=False, width=64)


def _bounds(meta: list) -> dict:
    out: dict = {}
    for m in meta:
        if isinstance(m, at.Ge):
            out["min_value"] = m.ge
        elif isinstance(m, at.Gt):
            out["min_value"] = m.gt + (1e-6 if isinstance(m.gt, float) else 1)
        elif isinstance(m, at.Le):
            out["max_value"] = m.le
    return out


def for_annotation(ann, meta: list) -> st.SearchStrategy:
    origin = typing.get_origin(ann)
    if origin in (typing.Union, types.UnionType):
        return st.one_of(*[for_annotation(a, meta) for a in typing.get_args(ann)])
    if ann is type(None):
        return st.none()
    if ann is np.ndarray:  # ndarray fields: a 1-D array of the field's dtype
        validator = next(m.func for m in meta if isinstance(m, PlainValidator))
        return hnp.arrays(validator(np.zeros(0), None).dtype, st.integers(0, 8))
    if origin is list:
        return st.lists(for_annotation(typing.get_args(ann)[0], []), max_size=4)
    if origin is dict:
        k, v = typing.get_args(ann)
        return st.dictionaries(for_annotation(k, []), for_annotation(v, []), max_size=3)
    if isinstance(ann, type) and issubclass(ann, Enum):
        return st.sampled_from(list(ann))
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return model_strategy(ann)
    if ann is bool:
        return st.booleans()
    if ann is int:
        b = _bounds(meta)
        return st.integers(b.get("min_value", -(2**62)), b.get("max_value", 2**62))
    if ann is float:
        return st.floats(**_bounds(meta), **FLOAT)
    if ann is str:
        return st.text(max_size=12)
    raise NotImplementedError(f"no strategy for {ann!r}")


def model_strategy(model: type[BaseModel]) -> st.SearchStrategy:
    if model is CameraFrame:
        return camera_frames()
    if model is LidarScan:
        return lidar_scans()
    fields = {name: for_annotation(f.annotation, f.metadata) for name, f in model.model_fields.items()}
    return st.builds(model, **fields)


@st.composite
def camera_frames(draw) -> CameraFrame:
    enc = draw(st.sampled_from(list(PixelEncoding)))
    w, h = draw(st.integers(1, 8)), draw(st.integers(1, 6))
    ch = CHANNELS[enc]
    if ch == 2:  # YUV 4:2:2 frames have an even width (the model refuses an odd one)
        w = 2 * ((w + 1) // 2)
    shape = (h, w) if ch == 1 else (h, w, ch)
    data = draw(hnp.arrays(np.uint8, shape))
    return CameraFrame(stamp=draw(st.integers(0, 2**62)), camera_id=draw(st.text(max_size=8)),
                       encoding=enc, width=w, height=h, data=data,
                       exposure_us=draw(st.none() | st.floats(0, 1e5)))


@st.composite
def lidar_scans(draw) -> LidarScan:
    n = draw(st.integers(1, 181))  # a scan has at least one beam
    return LidarScan(stamp=draw(st.integers(0, 2**62)), scan_index=draw(st.integers(0, 2**40)),
                     ranges=draw(hnp.arrays(np.float32, n)),
                     flags=draw(hnp.arrays(np.uint16, n)),
                     reflectivity=draw(hnp.arrays(np.uint8, n)))
