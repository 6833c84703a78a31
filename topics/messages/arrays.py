"""The numpy array field type of bus messages, and arrays in their msgpack wire form.

On the wire an array is a map `{"__nd__": dtype, "shape": [...], "data": bin}` (or `"oob":
offset` into a buffer that travels beside the header, for camera frames). The field validator
accepts that map as well as arrays and lists, so a decoder can hand the plain unpacked body to
pydantic and build each array exactly once, inside validation, and only where the model has an
array (topics/codec.py); out-of-band buffers come as the validation context `{"oob": buffer}`.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

import numpy as np
from pydantic import PlainSerializer, PlainValidator, ValidationInfo, WithJsonSchema

ND = "__nd__"


_DTYPES: dict[str, np.dtype] = {}


def _dtype(name: str) -> np.dtype:
    dt = np.dtype(name)
    if dt.hasobject:
        raise ValueError(f"dtype {name!r} holds Python objects")
    if len(_DTYPES) < 64:  # bounded: a peer can send any string
        _DTYPES[name] = dt
    return dt


def from_wire(obj: dict, oob: bytes | memoryview | None = None) -> np.ndarray:
    """The array a wire map describes: a read-only `np.frombuffer` view, no copy.

    Raises ValueError for anything that is not a well-formed array map.
    """
    try:
        shape = obj["shape"]
        name = obj[ND]
        dt = _DTYPES.get(name) or _dtype(name)
        if type(shape) is not list:
            raise ValueError(f"shape {shape!r} is not a list")
        if "oob" in obj:
            if oob is None:
                raise ValueError("array refers to an out-of-band buffer that is missing")
            arr = np.frombuffer(oob, dt, _count(shape), obj["oob"])
        else:
            arr = np.frombuffer(obj["data"], dt)
            # 1-D is the common case (lidar scans, lane points): no generator, no prod.
            if len(shape) == 1 and type(shape[0]) is int and arr.size == shape[0]:
                return arr
            if arr.size != _count(shape):
                raise ValueError(f"{arr.size} items for shape {shape}")
        return arr if len(shape) == 1 else arr.reshape(shape)
    except (TypeError, ValueError, KeyError) as exc:
        raise ValueError(f"bad array: {exc}") from exc


def _count(shape: list) -> int:
    if not all(type(s) is int and s >= 0 for s in shape):
        raise ValueError(f"shape {shape!r} is not a list of sizes")
    return math.prod(shape)


def _array_validator(dtype: str | None):
    want = np.dtype(dtype) if dtype else None
    frombuffer = np.frombuffer

    def validate(value: Any, info: ValidationInfo) -> np.ndarray:
        if type(value) is dict:
            # The decoder's common case, inlined: a 1-D array of this field's dtype.
            shape, name, data = value.get("shape"), value.get(ND), value.get("data")
            if (type(name) is str and _DTYPES.get(name) is want and want is not None
                    and type(shape) is list and len(shape) == 1 and type(shape[0]) is int
                    and type(data) is bytes
                    and len(data) == shape[0] * want.itemsize):
                return frombuffer(data, want)
            if ND in value:
                # Out-of-band pixels come with the validation context (topics/codec.py).
                ctx = info.context
                value = from_wire(value, ctx.get("oob") if type(ctx) is dict else None)
        if isinstance(value, np.ndarray):
            # Frames are validated by header only: no copy, no pixel scan (notes/zenoh.md).
            if want is None or value.dtype is want or value.dtype == want:
                return value
            try:
                return value.astype(want)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"cannot make a {dtype} array from {value.dtype}") from exc
        try:
            return np.asarray(value, dtype=want)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"cannot make a {dtype or 'numeric'} array from {type(value).__name__}") from exc

    return validate


def _array_json(value: np.ndarray) -> list[Any]:
    return value.tolist()


def array_type(dtype: str | None = None) -> Any:
    """An ndarray field of `dtype`; JSON shows it as nested lists."""
    return Annotated[
        np.ndarray,
        PlainValidator(_array_validator(dtype)),
        PlainSerializer(_array_json, when_used="json"),
        WithJsonSchema({"type": "array", "description": f"ndarray ({dtype or 'any dtype'})"}),
    ]
