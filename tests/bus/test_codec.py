"""Every message round-trips through the msgpack codec; bad payloads give clear reasons."""

from __future__ import annotations

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from tests.bus.strategies import model_strategy
from topics import codec
from topics.messages import ALL_MESSAGES, CameraFrame, LidarScan, LineReport, Message


def same(a: object, b: object) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, BaseModel):
        return type(a) is type(b) and all(same(v, getattr(b, k)) for k, v in a.__dict__.items())
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(same, a, b))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return a == b and type(a) is type(b)


@pytest.mark.parametrize("model", ALL_MESSAGES, ids=lambda m: m.__name__)
@settings(max_examples=60, suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(data=st.data())
def test_round_trip(model: type[Message], data: st.DataObject) -> None:
    msg = data.draw(model_strategy(model))
    assert same(msg, codec.decode(model, codec.encode(msg)))
    header, oob = codec.encode_split(msg)
    assert same(msg, codec.decode(model, header, b"".join(oob)))


def test_big_frame_goes_out_of_band_and_decodes_without_copy() -> None:
    data = np.arange(480 * 640 * 2, dtype=np.uint32).astype(np.uint8).reshape(480, 640, 2)
    f = CameraFrame(stamp=1, camera_id="c", encoding="yuyv", width=640, height=480, data=data)
    header, oob = codec.encode_split(f)
    assert len(header) < 300 and len(oob) == 1
    blob = b"".join(oob)
    got = codec.decode(CameraFrame, header, blob)
    assert np.array_equal(got.data, data)
    assert got.data.base is not None and not got.data.flags.writeable  # a view on `blob`


@given(st.binary(max_size=300))
def test_random_bytes_raise_only_decode_error(blob: bytes) -> None:
    try:
        codec.decode(LineReport, blob)
    except codec.DecodeError as exc:
        assert exc.reason
    else:  # pragma: no cover - a random blob is never a valid LineReport
        raise AssertionError("random bytes decoded")


def _scan(**arrays: object) -> bytes:
    good = {"ranges": np.zeros(3, np.float32), "flags": np.zeros(3, np.uint16),
            "reflectivity": np.zeros(3, np.uint8)}
    body = {"stamp": 1} | {k: {"__nd__": v.dtype.str, "shape": [3], "data": v.tobytes()}
                            for k, v in good.items()} | arrays
    return msgpack.packb(["dex.LidarScan", 1, 0, body])


@pytest.mark.parametrize(
    "model, payload, reason",
    [
        (LineReport, msgpack.packb(["dex.Clock", 1, 0, {"stamp": 1}]), "not the expected"),
        (LineReport, msgpack.packb(["dex.LineReport", 2, 0, {"stamp": 1}]), "newer"),
        (LineReport, msgpack.packb(["dex.LineReport", 1, 0, {"stamp": -1}]), "field stamp"),
        (LineReport, msgpack.packb(["dex.LineReport", 1, 0, {"stamp": 1, "fits": [{"a": 1}]}]),
         "fits.0"),
        (LineReport, msgpack.packb({"stamp": 1}), "envelope"),
        (LineReport, msgpack.packb(["dex.LineReport", 1, 0, [1]]), "not a map"),
        (LidarScan, _scan(ranges={"__nd__": "<f8", "shape": [9], "data": b"x"}),
         "field ranges.*bad array"),
        (LidarScan, _scan(flags={"__nd__": "|O", "shape": [1], "data": b"12345678"}),
         "field flags.*bad array"),
        (LidarScan, _scan(ranges={"__nd__": "<f4", "shape": [-1], "data": b"1234"}),
         "field ranges.*bad array"),
        (LidarScan, _scan(ranges={"__nd__": "<f4", "shape": "ab", "data": b"1234"}),
         "field ranges.*bad array"),
        (LidarScan, _scan(ranges={"__nd__": "<f4", "shape": [3], "oob": 0}),
         "field ranges.*out-of-band"),
        (LidarScan, _scan(ranges={"__nd__": "<f4", "shape": [2], "data": b"12345678"}),
         "lengths differ"),
    ],
)
def test_refusals_say_why(model: type[Message], payload: bytes, reason: str) -> None:
    with pytest.raises(codec.DecodeError, match=reason):
        codec.decode(model, payload)


def test_wire_arrays_of_another_dtype_are_converted() -> None:
    got = codec.decode(LidarScan, _scan(ranges={"__nd__": "<f8", "shape": [3],
                                                "data": np.arange(3.0).tobytes()}))
    assert got.ranges.dtype == np.float32 and got.ranges.tolist() == [0.0, 1.0, 2.0]


def test_encoding_is_the_same_from_any_thread_and_after_a_failure() -> None:
    import threading

    scan = LidarScan(stamp=3, ranges=np.ones(4, np.float32), flags=np.zeros(4, np.uint16),
                     reflectivity=np.zeros(4, np.uint8))
    want = codec.encode(scan)
    bad = LineReport.model_construct(stamp=1, fits=[object()])
    with pytest.raises(TypeError):
        codec.encode(bad)
    assert codec.encode(scan) == want
    got: list[bytes] = []
    t = threading.Thread(target=lambda: got.append(codec.encode(scan)))
    t.start()
    t.join(5)
    assert got == [want]
    non_contiguous = scan.model_copy(update={"ranges": np.ones(8, np.float32)[::2]})
    assert codec.encode(non_contiguous) == want


def test_newer_minor_version_with_extra_field_is_accepted() -> None:
    body = {"stamp": 5, "source": "x", "fits": [], "future_field": 1}
    got = codec.decode(LineReport, msgpack.packb(["dex.LineReport", 1, 7, body]))
    assert got.stamp == 5


def test_only_array_fields_are_read_as_arrays() -> None:
    from topics.messages import ModuleStatus

    odd = {"__nd__": 1, "shape": 2, "data": 3}  # a dict field whose keys look like an array map
    msg = ModuleStatus(stamp=1, module="m", timeouts=odd)
    big = CameraFrame(stamp=1, camera_id="c", encoding="mono8", width=640, height=480,
                      data=np.zeros((480, 640), np.uint8))
    header, oob = codec.encode_split(msg)
    assert codec.decode(ModuleStatus, codec.encode(msg)).timeouts == odd
    assert codec.decode(ModuleStatus, header, b"".join(oob)).timeouts == odd
    header, oob = codec.encode_split(big)
    assert codec.decode(CameraFrame, header, b"".join(oob)).data.shape == (480, 640)


def test_an_odd_width_yuv422_frame_is_refused_by_the_model() -> None:
    # It passed validation, then every camera detector's cvtColor raised on it, frame by frame.
    import numpy as np
    import pytest
    from pydantic import ValidationError

    from topics.messages import CameraFrame

    with pytest.raises(ValidationError, match="needs an even width"):
        CameraFrame(stamp=1, camera_id="c", encoding="yuyv", width=641, height=2,
                    data=np.zeros((2, 641, 2), np.uint8))
