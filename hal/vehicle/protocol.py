"""Wire protocol of the vehicle link (thesis 5.1: "The Vehicle Controller receives UDP packets
containing driving paths of 'breadcrumbs'"; 5.2.2 the breadcrumb contents).

One datagram = a 12-byte header and a msgpack map (docs/vehicle_link.md has the layout):

    magic  b"DXVL"  4 bytes
    version         u8   (1)
    type            u8   (1 breadcrumbs, 2 physical state, 16/17 map query/response)
    flags           u16  (0; reserved)
    sequence        u32  the sender's datagram counter
    body            msgpack map, float arrays as little-endian float64 `bin`

Independent of pydantic and of the bus: pure encode/decode of plain dataclasses, with every
field validated on decode (breadcrumbs on encode too, by the same code). A bad datagram
raises `ProtocolError` whose `kind` is what receivers count: oversized, malformed, version,
type.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import msgpack
import numpy as np
from numpy.typing import NDArray

MAGIC = b"DXVL"
VERSION = 1
HEADER = struct.Struct("!4sBBHI")
#: Largest datagram accepted or sent, bytes; a 1000-point trail is about 24 KB.
MAX_DATAGRAM = 32768
MAX_POINTS = 1000


class MsgType(IntEnum):
    BREADCRUMBS = 1
    STATE = 2
    MAP_QUERY = 16
    MAP_RESPONSE = 17


class ProtocolError(ValueError):
    """A datagram that is not a valid message. `kind` is one of DROP_KINDS."""

    def __init__(self, kind: str, reason: str) -> None:
        super().__init__(f"{kind}: {reason}")
        self.kind, self.reason = kind, reason


DROP_KINDS = ("oversized", "malformed", "version", "type", "peer")


@dataclass(frozen=True)
class Frame:
    type: MsgType
    sequence: int
    body: dict[str, Any]


@dataclass(frozen=True)
class WireBreadcrumbs:
    """A breadcrumb trail: points about 1 m apart with a speed limit each (thesis 5.2.2)."""

    stamp: int  # ns, when the path was made
    latitude: NDArray[np.float64]
    longitude: NDArray[np.float64]
    speed_limit: NDArray[np.float64]  # m/s per point
    lane_width: float = 3.6  # m
    segment_id: int = 0
    lane_id: int = 0
    path_id: int = 0  # the sender's path number (Breadcrumbs.sequence)


@dataclass(frozen=True)
class WireState:
    """The physical state (Appendix C world frame): lat/lon deg, heading deg clockwise from
    north, speed m/s, yaw rate deg/s clockwise, acceleration m/s^2, angles deg."""

    stamp: int
    latitude: float
    longitude: float
    heading: float
    speed: float = 0.0
    yaw_rate: float = 0.0
    acceleration: float = 0.0
    altitude: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0
    steering: float = 0.0
    gps_ok: bool = True


# -- framing ----------------------------------------------------------------------------------
def encode_frame(kind: MsgType, sequence: int, body: dict[str, Any]) -> bytes:
    data = HEADER.pack(MAGIC, VERSION, int(kind), 0, sequence & 0xFFFFFFFF) + msgpack.packb(body, use_bin_type=True)
    if len(data) > MAX_DATAGRAM:
        raise ValueError(f"message is {len(data)} bytes, above the {MAX_DATAGRAM}-byte datagram limit")
    return data


def decode_frame(data: bytes) -> Frame:
    """Header checks in the order a receiver counts them: size, magic/shape, version, type."""
    if len(data) > MAX_DATAGRAM:
        raise ProtocolError("oversized", f"{len(data)} bytes > {MAX_DATAGRAM}")
    if len(data) < HEADER.size:
        raise ProtocolError("malformed", f"{len(data)} bytes is shorter than the {HEADER.size}-byte header")
    magic, version, kind, _flags, seq = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise ProtocolError("malformed", f"bad magic {magic!r}")
    if version != VERSION:
        raise ProtocolError("version", f"version {version}, this end speaks {VERSION}")
    try:
        mtype = MsgType(kind)
    except ValueError:
        raise ProtocolError("type", f"unknown message type {kind}") from None
    try:
        body = msgpack.unpackb(data[HEADER.size:], raw=False, strict_map_key=True)
    except Exception as exc:  # msgpack raises several unrelated types on garbage
        raise ProtocolError("malformed", f"body is not msgpack ({type(exc).__name__})") from None
    if not isinstance(body, dict):
        raise ProtocolError("malformed", "body is not a map")
    return Frame(mtype, seq, body)


# -- field validation -------------------------------------------------------------------------
def get_field(body: dict[str, Any], key: str, kind: type | tuple[type, ...], default: Any = ...) -> Any:
    if key not in body:
        if default is ...:
            raise ProtocolError("malformed", f"missing field {key!r}")
        return default
    value = body[key]
    if isinstance(value, bool) and kind is not bool:
        raise ProtocolError("malformed", f"field {key!r} is a bool")
    if not isinstance(value, kind):
        raise ProtocolError("malformed", f"field {key!r} has type {type(value).__name__}")
    return value


def num_field(body: dict[str, Any], key: str, lo: float = -math.inf, hi: float = math.inf, default: Any = ...) -> float:
    value = float(get_field(body, key, (int, float), default))
    if not math.isfinite(value) or not lo <= value <= hi:
        raise ProtocolError("malformed", f"field {key!r} = {value} is outside {lo}..{hi}")
    return value


def int_field(body: dict[str, Any], key: str, default: Any = ...) -> int:
    value = get_field(body, key, int, default)
    if not 0 <= value < 2**63:
        raise ProtocolError("malformed", f"field {key!r} = {value} is out of range")
    return int(value)


def array_field(body: dict[str, Any], key: str) -> NDArray[np.float64]:
    raw = get_field(body, key, bytes)
    if len(raw) % 8:
        raise ProtocolError("malformed", f"field {key!r} is {len(raw)} bytes, not whole float64s")
    arr = np.frombuffer(raw, dtype="<f8").astype(np.float64)
    if not np.all(np.isfinite(arr)):
        raise ProtocolError("malformed", f"field {key!r} has non-finite values")
    return arr


def pack_array(a: NDArray[np.float64]) -> bytes:
    return np.ascontiguousarray(a, dtype="<f8").tobytes()


# -- breadcrumbs ------------------------------------------------------------------------------
def breadcrumbs_body(msg: WireBreadcrumbs) -> dict[str, Any]:
    """The msgpack map of a trail, unchecked (encode_breadcrumbs checks it)."""
    return {
        "stamp": int(msg.stamp), "lat": pack_array(msg.latitude), "lon": pack_array(msg.longitude),
        "speed": pack_array(msg.speed_limit), "lane_width": float(msg.lane_width),
        "segment": int(msg.segment_id), "lane": int(msg.lane_id), "path": int(msg.path_id),
    }


def encode_breadcrumbs(msg: WireBreadcrumbs, sequence: int) -> bytes:
    """Raises ProtocolError (a ValueError) for a trail the receiver would refuse: the body is
    checked by the decoder's own `breadcrumbs_from_body`, so both ends apply one set of rules.
    The shapes are checked first: the wire has flat arrays, so a (25, 2) longitude would
    pass for 50 points."""
    shapes = [np.shape(a) for a in (msg.latitude, msg.longitude, msg.speed_limit)]
    if any(len(shape) != 1 for shape in shapes):
        raise ProtocolError("malformed", f"lat/lon/speed must be 1-D arrays of equal length; shapes are "
                                         f"{', '.join(str(shape) for shape in shapes)}")
    body = breadcrumbs_body(msg)
    breadcrumbs_from_body(body)
    return encode_frame(MsgType.BREADCRUMBS, sequence, body)


def breadcrumbs_from_body(body: dict[str, Any]) -> WireBreadcrumbs:
    raw = [get_field(body, key, bytes) for key in ("lat", "lon", "speed")]
    sizes = {len(r) for r in raw}
    if len(sizes) != 1:
        raise ProtocolError("malformed", f"lat/lon/speed lengths differ ({', '.join(str(len(r) // 8) for r in raw)})")
    size = sizes.pop()
    n = size // 8
    if size % 8 or not 1 <= n <= MAX_POINTS:
        raise ProtocolError("malformed", f"a trail has 1..{MAX_POINTS} points (float64); got {size} bytes per array")
    # One buffer, two reductions: NaN and inf show up in the min/max, and so do range errors.
    arr = np.frombuffer(b"".join(raw), dtype="<f8").reshape(3, n)
    lo, hi = arr.min(axis=1), arr.max(axis=1)
    if not all(math.isfinite(v) for v in (*lo, *hi)):
        raise ProtocolError("malformed", "non-finite point values")
    if lo[0] < -90 or hi[0] > 90 or lo[1] < -180 or hi[1] > 180:
        raise ProtocolError("malformed", "latitude/longitude out of range")
    if lo[2] < 0:
        raise ProtocolError("malformed", "negative speed limit")
    return WireBreadcrumbs(
        stamp=int_field(body, "stamp"), latitude=arr[0], longitude=arr[1], speed_limit=arr[2],
        lane_width=num_field(body, "lane_width", 0.1, 100.0), segment_id=int_field(body, "segment", 0),
        lane_id=int_field(body, "lane", 0), path_id=int_field(body, "path", 0),
    )


# -- physical state ---------------------------------------------------------------------------
_STATE_FIELDS = {  # wire key -> (attribute, lo, hi)
    "lat": ("latitude", -90.0, 90.0), "lon": ("longitude", -180.0, 180.0),
    "heading": ("heading", -360.0, 720.0), "speed": ("speed", -100.0, 100.0),
    "yaw_rate": ("yaw_rate", -3600.0, 3600.0), "accel": ("acceleration", -100.0, 100.0),
    "alt": ("altitude", -1000.0, 10000.0), "pitch": ("pitch", -90.0, 90.0),
    "roll": ("roll", -180.0, 180.0), "steer": ("steering", -90.0, 90.0),
}
_STATE_REQUIRED = ("lat", "lon", "heading")


def encode_state(msg: WireState, sequence: int) -> bytes:
    """Raises ProtocolError (a ValueError) for a state the receiver would refuse (a NaN
    position, a number out of range), checked by the decoder's own `state_from_body`."""
    body: dict[str, Any] = {"stamp": int(msg.stamp), "gps_ok": bool(msg.gps_ok)}
    for key, (attr, _lo, _hi) in _STATE_FIELDS.items():
        body[key] = float(getattr(msg, attr))
    state_from_body(body)
    return encode_frame(MsgType.STATE, sequence, body)


def state_from_body(body: dict[str, Any]) -> WireState:
    values: dict[str, Any] = {"stamp": int_field(body, "stamp"), "gps_ok": get_field(body, "gps_ok", bool, True)}
    for key, (attr, lo, hi) in _STATE_FIELDS.items():
        default = ... if key in _STATE_REQUIRED else 0.0
        values[attr] = num_field(body, key, lo, hi, default)
    return WireState(**values)


def decode(data: bytes) -> tuple[Frame, WireBreadcrumbs | WireState | dict[str, Any]]:
    """Any vehicle-link datagram to (frame, message); map messages stay plain maps here."""
    frame = decode_frame(data)
    if frame.type is MsgType.BREADCRUMBS:
        return frame, breadcrumbs_from_body(frame.body)
    if frame.type is MsgType.STATE:
        return frame, state_from_body(frame.body)
    return frame, frame.body
