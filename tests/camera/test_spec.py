"""Camera specs and the backend registry."""

from __future__ import annotations

import pytest

from hal.camera import CameraSpec, SpecError, open_camera, parse_spec, register_backend
from hal.camera.base import CameraInfo
from hal.camera.frame import Frame
from hal.camera.registry import schemes
from hal.camera.spec import choice, flag, positive_float, positive_int
from topics.messages import PixelEncoding


def test_parse_v4l2_spec() -> None:
    s = parse_spec("v4l2:/dev/video0?width=640&height=480&fps=15&format=YUYV")
    assert (s.scheme, s.target) == ("v4l2", "/dev/video0")
    assert s.query == {"width": "640", "height": "480", "fps": "15", "format": "YUYV"}
    opts = s.take({"width": positive_int(), "height": positive_int(), "fps": positive_float(),
                   "format": choice(("YUYV", "MJPG"), upper=True), "loop": flag(False)})
    assert opts == {"width": 640, "height": 480, "fps": 15.0, "format": "YUYV", "loop": False}


def test_parse_without_query_and_with_glob() -> None:
    assert parse_spec("sim:front_center") == CameraSpec("sim", "front_center", {}, "sim:front_center")
    s = parse_spec("images:/data/run 1/*.png?fps=10")
    assert s.target == "/data/run 1/*.png" and s.query == {"fps": "10"}


@pytest.mark.parametrize(
    ("text", "part"),
    [
        ("", "(empty)"),
        ("/dev/video0", "/dev/video0"),  # no scheme
        ("V4L2:/dev/video0", "V4L2:"),
        ("v4l2:/dev/video0?width", "?width"),  # not key=value
        ("v4l2:/dev/video0?fps=15&fps=30", "fps="),
    ],
)
def test_bad_syntax_names_the_part(text: str, part: str) -> None:
    with pytest.raises(SpecError) as err:
        parse_spec(text)
    assert err.value.part == part
    assert repr(text) in str(err.value) and part in str(err.value)


@pytest.mark.parametrize(
    ("query", "part", "expect"),
    [
        ("width=-3", "width='-3'", "positive integer"),
        ("fps=fast", "fps='fast'", "positive number"),
        ("loop=maybe", "loop='maybe'", "0 or 1"),
        ("format=RGGB", "format='RGGB'", "YUYV|MJPG"),
        ("exposure=3", "exposure=", "takes format, fps, loop, width"),
    ],
)
def test_bad_values_name_the_parameter(query: str, part: str, expect: str) -> None:
    s = parse_spec(f"v4l2:/dev/video0?{query}")
    params = {"width": positive_int(), "fps": positive_float(), "loop": flag(),
              "format": choice(("YUYV", "MJPG"), upper=True)}
    with pytest.raises(SpecError) as err:
        s.take(params)
    assert err.value.part == part and expect in str(err.value)
    assert "v4l2:/dev/video0?" in str(err.value)


class _Still:
    """A real (tiny) backend, registered the way hal.sim registers `sim:`."""

    def __init__(self, spec: CameraSpec) -> None:
        self.spec = spec
        self.info = CameraInfo(4, 2, 0.0, PixelEncoding.MONO8)
        self.dropped = 0
        self.value = int(spec.take({"value": positive_int(7)})["value"])

    def read(self, timeout_s: float = 1.0) -> Frame:
        import numpy as np

        return Frame(np.full((2, 4), self.value, np.uint8), PixelEncoding.MONO8, 1, 0)

    def close(self) -> None:
        pass


def test_register_backend_opens_its_scheme() -> None:
    register_backend("stilltest", _Still)
    assert "stilltest" in schemes()
    cam = open_camera("stilltest:x?value=9")
    assert int(cam.read().data[0, 0]) == 9
    with pytest.raises(SpecError, match="value='0'"):
        open_camera("stilltest:x?value=0")


def test_unknown_scheme_lists_the_known_ones() -> None:
    with pytest.raises(SpecError) as err:
        open_camera("gige:cam0")
    msg = str(err.value)
    assert "unknown camera scheme" in msg and "v4l2" in msg and "file" in msg


def test_sim_scheme_is_loaded_lazily_from_hal_sim() -> None:
    # Either hal.sim.camera_backend registers `sim:` on import, or the error says it is missing.
    try:
        import hal.sim.camera_backend  # noqa: F401
    except ModuleNotFoundError:
        with pytest.raises(SpecError, match="hal.sim"):
            open_camera("sim:front_center")
    else:
        from hal.camera.registry import backend_for

        assert backend_for(parse_spec("sim:front_center")) is not None


def test_register_rejects_bad_scheme_names() -> None:
    with pytest.raises(ValueError, match="lower-case"):
        register_backend("Bad-Scheme", _Still)
