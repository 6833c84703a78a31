"""Bus samples to self-contained MCAP message data and back (thesis 5.1, DESIGN.md "logs/").

A camera frame travels as two parts (topics/bus/wire.py): the sample's attachment is the msgpack
envelope whose arrays say `{"oob": offset}`, and the payload is the raw pixels. A log message
must decode with a stock msgpack reader, so the recorder re-packs the two into the plain
`codec.encode` form: the header alone is unpacked (a few hundred bytes; pixels are never
decoded) and each out-of-band reference becomes `{"data": <bin>}` sliced from the pixels.
Playback does the reverse so live subscribers receive frames exactly as a camera sends them.
"""

from __future__ import annotations

from typing import Any

import msgpack

from topics.codec import ND, OOB_MIN_BYTES, DecodeError


def _inline(node: Any, pixels: memoryview) -> Any:
    if isinstance(node, dict):
        if ND in node and "oob" in node:
            start = int(node["oob"])
            n = 1
            for s in node["shape"]:
                n *= int(s)
            nbytes = n * _itemsize(node[ND])
            if start < 0 or start + nbytes > len(pixels):
                raise DecodeError(f"out-of-band array [{start}, {start + nbytes}) outside payload")
            out = {k: v for k, v in node.items() if k != "oob"}
            out["data"] = pixels[start : start + nbytes]
            return out
        return {k: _inline(v, pixels) for k, v in node.items()}
    if isinstance(node, list):
        return [_inline(v, pixels) for v in node]
    return node


def _itemsize(dtype: str) -> int:
    digits = "".join(ch for ch in dtype if ch.isdigit())
    if not digits:
        raise DecodeError(f"array dtype {dtype!r} has no item size")
    return int(digits)


def from_sample(payload: bytes, attachment: bytes | None) -> tuple[bytes, str, int]:
    """(self-contained data, schema name, stamp) of one bus sample.

    Raises DecodeError when the sample is not a codec envelope.
    """
    try:
        env = msgpack.unpackb(attachment if attachment is not None else payload, raw=False,
                              strict_map_key=False)
    except Exception as exc:  # msgpack raises several unrelated types on garbage
        raise DecodeError(f"not msgpack: {type(exc).__name__}: {exc}") from exc
    if not isinstance(env, list) or len(env) != 4 or not isinstance(env[0], str):
        raise DecodeError("not a message envelope [schema, major, minor, body]")
    body = env[3]
    stamp = body.get("stamp", 0) if isinstance(body, dict) else 0
    if not isinstance(stamp, int) or stamp < 0:
        stamp = 0
    if attachment is None:
        return payload, env[0], stamp
    try:
        data = msgpack.packb(_inline(env, memoryview(payload)), use_bin_type=True)
    except DecodeError:
        raise
    except Exception as exc:  # a header that is msgpack but not a codec array map: whatever a peer sent
        raise DecodeError(f"bad out-of-band array header: {type(exc).__name__}: {exc}") from exc
    return data, env[0], stamp


def _outline(node: Any, parts: list[bytes], offset: list[int]) -> Any:
    if isinstance(node, dict):
        data = node.get("data")
        if ND in node and isinstance(data, bytes) and len(data) >= OOB_MIN_BYTES:
            out = {k: v for k, v in node.items() if k != "data"}
            out["oob"] = offset[0]
            parts.append(data)
            offset[0] += len(data)
            return out
        return {k: _outline(v, parts, offset) for k, v in node.items()}
    if isinstance(node, list):
        return [_outline(v, parts, offset) for v in node]
    return node


def split(data: bytes) -> tuple[bytes, bytes | None]:
    """(payload, attachment) to put on the bus: big arrays go out of band again.

    Small messages are returned unchanged with no attachment (no unpacking at all).
    """
    if len(data) < OOB_MIN_BYTES:
        return data, None
    env = msgpack.unpackb(data, raw=False, strict_map_key=False)
    parts: list[bytes] = []
    header = msgpack.packb(_outline(env, parts, [0]), use_bin_type=True)
    if not parts:
        return data, None
    return b"".join(parts), header
