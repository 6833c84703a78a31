"""msgpack codec for bus messages (DESIGN.md "Messages", notes/zenoh.md "Codec costs").

Wire form: a msgpack array `[schema, major, minor, body]`, the envelope that lets a reader refuse
a payload of another schema or a newer major version with a clear reason.

numpy arrays travel as raw buffers: a map `{"__nd__": dtype, "shape": [...], "data": bin}`.
Packing passes a `memoryview` (75 us for a 640x480x3 frame, against 800 us for `tobytes()`), and
decoding is `np.frombuffer` over the unpacked bytes: read-only arrays, no further copy.

Large arrays can go out of band (`encode_split`): the body keeps `{"__nd__", "shape", "oob":
offset}` and the pixels go in a separate buffer, so the bus can put them in Zenoh shared memory
with the small header beside them as the sample's attachment.
"""

from __future__ import annotations

import math
from enum import Enum
from typing import Any, TypeVar

import msgpack
import numpy as np
from pydantic import BaseModel, ValidationError

from topics.messages import Message

M = TypeVar("M", bound=Message)

ND = "__nd__"
#: Arrays at least this big go out of band in `encode_split` (camera frames, not lidar scans).
OOB_MIN_BYTES = 64 * 1024


class DecodeError(ValueError):
    """A payload that cannot become the expected message; `reason` says why."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def _packer_default(oob: list[memoryview] | None):
    """msgpack's hook for what it cannot pack itself; it walks the rest in C."""
    offset = [0]

    def default(value: Any) -> Any:
        if isinstance(value, BaseModel):
            return value.__dict__
        if isinstance(value, np.ndarray):
            arr = value if value.flags.c_contiguous else np.ascontiguousarray(value)
            head: dict[str, Any] = {ND: arr.dtype.str, "shape": list(arr.shape)}
            buf = memoryview(arr).cast("B") if arr.size else b""
            if oob is not None and arr.nbytes >= OOB_MIN_BYTES:
                head["oob"] = offset[0]
                oob.append(buf)  # type: ignore[arg-type]
                offset[0] += arr.nbytes
            else:
                head["data"] = buf
            return head
        if isinstance(value, Enum):
            return value.value
        if isinstance(value, np.generic):
            return value.item()
        if isinstance(value, (set, frozenset)):
            return sorted(value)
        raise TypeError(f"cannot encode {type(value).__name__}")

    return default


def _envelope(msg: Message, oob: list[memoryview] | None) -> bytes:
    major, minor = msg.VERSION
    return msgpack.packb([msg.SCHEMA, major, minor, msg], default=_packer_default(oob),
                         use_bin_type=True)


def encode(msg: Message) -> bytes:
    """One self-contained payload."""
    return _envelope(msg, None)


def encode_split(msg: Message) -> tuple[bytes, list[memoryview]]:
    """A small header and the out-of-band array buffers (concatenate them in order)."""
    oob: list[memoryview] = []
    header = _envelope(msg, oob)
    return header, oob


def _arrays(oob: memoryview | bytes | None):
    def hook(obj: dict) -> Any:
        if ND not in obj:
            return obj
        try:
            shape = obj["shape"]
            count = math.prod(shape)
            if "oob" in obj:
                if oob is None:
                    raise DecodeError("array refers to an out-of-band buffer that is missing")
                arr = np.frombuffer(oob, dtype=obj[ND], count=count, offset=obj["oob"])
            else:
                arr = np.frombuffer(obj["data"], dtype=obj[ND])
                if arr.size != count:
                    raise ValueError(f"{arr.size} items for shape {shape}")
            return arr if len(shape) == 1 else arr.reshape(shape)
        except DecodeError:
            raise
        except (TypeError, ValueError, KeyError) as exc:
            raise DecodeError(f"bad array field: {exc}") from exc

    return hook


def peek_schema(payload: bytes | memoryview) -> tuple[str, int, int]:
    """Schema name and version of a payload, without building the message."""
    try:
        unpacker = msgpack.Unpacker(raw=False)
        unpacker.feed(payload)
        n = unpacker.read_array_header()
        if n != 4:
            raise DecodeError(f"envelope has {n} items, expected 4")
        return unpacker.unpack(), unpacker.unpack(), unpacker.unpack()
    except DecodeError:
        raise
    except Exception as exc:  # msgpack raises several unrelated types on garbage
        raise DecodeError(f"not a msgpack envelope: {exc}") from exc


def decode_body(
    payload: bytes | memoryview, oob: bytes | memoryview | None = None
) -> tuple[str, int, int, Any]:
    """Unpack an envelope into (schema, major, minor, plain body) without validation."""
    try:
        env = msgpack.unpackb(payload, raw=False, object_hook=_arrays(oob), strict_map_key=False)
    except DecodeError:
        raise
    except Exception as exc:
        raise DecodeError(f"not msgpack: {type(exc).__name__}: {exc}") from exc
    if not isinstance(env, list) or len(env) != 4:
        raise DecodeError("not a message envelope [schema, major, minor, body]")
    schema, major, minor, body = env
    if not isinstance(schema, str) or not isinstance(major, int) or not isinstance(minor, int):
        raise DecodeError("envelope header is not (str, int, int)")
    return schema, major, minor, body


def decode(model: type[M], payload: bytes | memoryview, oob: bytes | memoryview | None = None) -> M:
    """Payload to a validated `model`, or DecodeError with the reason."""
    schema, major, _minor, body = decode_body(payload, oob)
    if schema != model.SCHEMA:
        raise DecodeError(f"schema {schema!r} is not the expected {model.SCHEMA!r}")
    if major > model.VERSION[0]:
        raise DecodeError(
            f"{schema} version {major}.x is newer than this reader's {model.VERSION[0]}.x"
        )
    if not isinstance(body, dict):
        raise DecodeError("message body is not a map")
    try:
        return model.model_validate(body)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(root)"
        raise DecodeError(f"{schema}: field {where}: {first['msg']}") from exc
