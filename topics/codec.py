"""msgpack codec for bus messages (DESIGN.md "Messages", notes/zenoh.md "Codec costs").

Wire form: a msgpack array `[schema, major, minor, body]`, the envelope that lets a reader refuse
a payload of another schema or a newer major version with a clear reason.

numpy arrays travel as raw buffers: a map `{"__nd__": dtype, "shape": [...], "data": bin}`.
Packing passes a `memoryview` (75 us for a 640x480x3 frame, against 800 us for `tobytes()`), and
decoding is `np.frombuffer` over the unpacked bytes: read-only arrays, no further copy.

Large arrays can go out of band (`encode_split`): the body keeps `{"__nd__", "shape", "oob":
offset}` and the pixels go in a separate buffer, so the bus can put them in Zenoh shared memory
with the small header beside them as the sample's attachment.

Speed (this runs on every message, on a cold cache, between two thread switches): each thread
keeps its msgpack Packers, so a message costs one C walk with a Python hook per model and per
array; and `decode` hands msgpack's plain output to pydantic, whose array validator builds each
array from its wire map, so no Python hook runs per map while unpacking.
"""

from __future__ import annotations

import threading
from enum import Enum
from typing import Any, TypeVar

import msgpack
import numpy as np
from pydantic import BaseModel, ValidationError

from topics.messages import Message
from topics.messages.arrays import ND, from_wire

__all__ = ["ND", "OOB_MIN_BYTES", "DecodeError", "decode", "decode_body", "encode",
           "encode_split", "peek_schema"]

M = TypeVar("M", bound=Message)

#: Arrays at least this big go out of band in `encode_split` (camera frames, not lidar scans).
OOB_MIN_BYTES = 64 * 1024


class DecodeError(ValueError):
    """A payload that cannot become the expected message; `reason` says why."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class _Walker:
    """msgpack's hook for what it cannot pack itself (it walks the rest in C), with its Packer.

    One per thread and mode: a Packer is not thread-safe. With `split`, `oob` collects the big
    arrays' buffers of the message being packed; otherwise every array goes inline.
    """

    def __init__(self, split: bool) -> None:
        self.split = split
        self.oob: list[Any] = []
        self.offset = 0
        self.packer = msgpack.Packer(default=self.default, use_bin_type=True)

    def default(self, value: Any) -> Any:
        if isinstance(value, np.ndarray):
            # `.data` is a memoryview msgpack packs as bin without a copy (C-contiguous only).
            buf: Any = value.data if value.flags.c_contiguous else value.tobytes()
            dt = value.dtype
            name = _DTYPE_NAMES.get(dt)
            if name is None:
                name = dt.str
                if len(_DTYPE_NAMES) < 64:
                    _DTYPE_NAMES[dt] = name
            if self.split and value.nbytes >= OOB_MIN_BYTES:
                self.oob.append(buf.cast("B") if isinstance(buf, memoryview) else buf)
                head = {ND: name, "shape": value.shape, "oob": self.offset}
                self.offset += value.nbytes
                return head
            return {ND: name, "shape": value.shape, "data": buf}
        if isinstance(value, BaseModel):
            return value.__dict__
        if isinstance(value, Enum):
            return value.value
        if isinstance(value, np.generic):
            return value.item()
        if isinstance(value, (set, frozenset)):
            return sorted(value)
        raise TypeError(f"cannot encode {type(value).__name__}")

    def pack(self, msg: Message) -> bytes:
        major, minor = msg.VERSION
        # The body's __dict__ directly: one hook call fewer per message.
        return self.packer.pack([msg.SCHEMA, major, minor, msg.__dict__])


_unpackb = msgpack.unpackb
_local = threading.local()
_DTYPE_NAMES: dict[np.dtype, str] = {}


def _walker(split: bool) -> _Walker:
    name = "split" if split else "plain"
    w = getattr(_local, name, None)
    if w is None:
        w = _Walker(split)
        setattr(_local, name, w)
    return w


def encode(msg: Message) -> bytes:
    """One self-contained payload."""
    w = getattr(_local, "plain", None) or _walker(False)
    return w.pack(msg)


def encode_split(msg: Message) -> tuple[bytes, list[memoryview]]:
    """A small header and the out-of-band array buffers (concatenate them in order).

    The buffers are views of the message's arrays (or `bytes` copies of non-contiguous ones).
    """
    w = getattr(_local, "split", None) or _walker(True)
    w.oob, w.offset = [], 0
    try:
        header = w.pack(msg)
        return header, w.oob
    finally:
        w.oob = []


def _arrays(oob: memoryview | bytes | None):
    def hook(obj: dict) -> Any:
        if ND not in obj:
            return obj
        try:
            return from_wire(obj, oob)
        except ValueError as exc:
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


def _envelope(payload: bytes | memoryview, hook: Any) -> tuple[str, int, int, Any]:
    try:
        if hook is None:
            env = msgpack.unpackb(payload, raw=False, strict_map_key=False)
        else:
            env = msgpack.unpackb(payload, raw=False, object_hook=hook, strict_map_key=False)
    except DecodeError:
        raise
    except Exception as exc:
        raise DecodeError(f"not msgpack: {type(exc).__name__}: {exc}") from exc
    if type(env) is not list or len(env) != 4:
        raise DecodeError("not a message envelope [schema, major, minor, body]")
    schema, major, minor, body = env
    if type(schema) is not str or type(major) is not int or type(minor) is not int:
        raise DecodeError("envelope header is not (str, int, int)")
    return schema, major, minor, body


def decode_body(
    payload: bytes | memoryview, oob: bytes | memoryview | None = None
) -> tuple[str, int, int, Any]:
    """Unpack an envelope into (schema, major, minor, plain body) without validation; arrays
    anywhere in the body are built (ndarrays)."""
    return _envelope(payload, _arrays(oob))


def decode(model: type[M], payload: bytes | memoryview, oob: bytes | memoryview | None = None) -> M:
    """Payload to a validated `model`, or DecodeError with the reason.

    The body goes to pydantic as msgpack unpacked it: the model's array validators build the
    arrays from their wire maps (topics/messages/arrays.py), out-of-band ones from `oob`, so only
    fields the model declares as arrays are read as arrays.
    """
    if oob is None:  # the small-message path, inlined (it runs for every message)
        try:
            env = _unpackb(payload, raw=False, strict_map_key=False)
        except Exception as exc:
            raise DecodeError(f"not msgpack: {type(exc).__name__}: {exc}") from exc
        if (type(env) is list and len(env) == 4 and env[0] == model.SCHEMA
                and type(env[1]) is int and env[1] <= model.VERSION[0]
                and type(env[2]) is int and type(env[3]) is dict):
            return _validate(model, env[0], env[3])
    schema, major, _minor, body = _envelope(payload, None)
    if schema != model.SCHEMA:
        raise DecodeError(f"schema {schema!r} is not the expected {model.SCHEMA!r}")
    if major > model.VERSION[0]:
        raise DecodeError(
            f"{schema} version {major}.x is newer than this reader's {model.VERSION[0]}.x"
        )
    if type(body) is not dict:
        raise DecodeError("message body is not a map")
    return _validate(model, schema, body, None if oob is None else {"oob": oob})


def _validate(model: type[M], schema: str, body: dict, context: dict | None = None) -> M:
    try:
        return model.__pydantic_validator__.validate_python(body, context=context)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(root)"
        raise DecodeError(f"{schema}: field {where}: {first['msg']}") from exc
