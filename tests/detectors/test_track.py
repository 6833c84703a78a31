"""The region detectors' own centre carried between frames (detect_common/track.py, thesis 6.2)."""

from __future__ import annotations

import numpy as np

from modules.color_roadbed import ColorRoadbed, ColorRoadbedParams
from modules.detect_common.synthetic import GroundGrid, dexter_camera, render, two_lane_road
from modules.detect_common.track import CentreTrack
from modules.lanegeom import Fit, to_line_fit
from modules.texture_road import TextureRoad, TextureRoadParams
from topics.messages.lines import LinePosition, RoadContext

L, R = LinePosition.LEFT_CURB, LinePosition.RIGHT


def edge(c: float, pos: LinePosition, strength: float = 0.8, a: float = 0.0) -> Fit:
    return Fit(a, 0.0, c, valid_length=25.0, strength=strength, position=pos, start=4.0)


def test_centre_between_own_edges_then_straight_after_max_age() -> None:
    t = CentreTrack(max_age=1, lone_shift=0.5)
    assert np.allclose(t.centre(None, 7.0), 0.0)  # no history: straight ahead
    t.update([edge(-4.0, L, a=0.01), edge(2.0, R, a=0.01)])
    assert np.allclose(t.centre(None, 7.0), [0.01, 0.0, -1.0])
    t.update([])  # one missed frame is bridged
    assert np.allclose(t.centre(None, 7.0), [0.01, 0.0, -1.0])
    t.update([])
    assert np.allclose(t.centre(None, 7.0), 0.0)


def test_one_side_weak_fits_and_implausible_pairs() -> None:
    t = CentreTrack(lone_shift=0.5)
    t.update([edge(-3.0, L), edge(2.0, R, strength=0.1)])  # the weak right edge is not tracked
    assert np.allclose(t.centre(None, 7.0), [0.0, 0.0, 0.5])  # left edge + half the road width
    assert np.allclose(CentreTrack(left=t.left).centre(None, 7.0), 0.0)  # by default only pairs count
    t.reset()
    t.update([edge(-1.0, L, strength=0.5), edge(-0.5, R, strength=0.9)])  # 0.5 m apart: not a road
    assert np.allclose(t.centre(None, 7.0), [0.0, 0.0, -4.0])  # the stronger one alone


def test_context_centreline_wins_and_tracking_can_be_off() -> None:
    ctx = RoadContext(stamp=0, centerline=to_line_fit(Fit(0.0, 0.1, 0.3, valid_length=20.0)))
    t = CentreTrack(max_age=0)
    t.update([edge(-4.0, L), edge(2.0, R)])
    assert np.allclose(t.centre(ctx, 7.0), [0.0, 0.1, 0.3])
    assert np.allclose(t.centre(None, 7.0), 0.0)


def test_move_carries_edges_into_the_new_vehicle_frame() -> None:
    t = CentreTrack()
    t.update([edge(-2.0, L), edge(2.0, R)])
    t.move(0.0, 3.0, 0.0)  # 3 m straight on: straight edges stay where they were
    assert np.allclose(t.centre(None, 4.0), 0.0, atol=1e-9)
    assert abs(t.left.fit.start - 1.0) < 1e-9
    t.move(0.0, 0.0, np.radians(10.0))  # turned right: the road ahead now bends to the left
    x10 = np.polyval(t.centre(None, 4.0), 10.0)
    assert abs(x10 + 10.0 * np.tan(np.radians(10.0))) < 0.05


def test_detectors_follow_their_own_last_edges_and_single_images_stay_straight() -> None:
    """A fresh core (one image) seeds straight ahead; after a frame it seeds on its own edges,
    and with tracking off it behaves like a fresh core on every frame."""
    cal = dexter_camera().calibration("front_center")
    road = two_lane_road(offset=-1.8, paint=(), margin=0.0)
    img = render(road, GroundGrid(cal))
    ctx = RoadContext(stamp=0, lane_width=3.6, num_lanes=2)
    for core, off in ((ColorRoadbed(), ColorRoadbed(ColorRoadbedParams(track_age=0))),
                      (TextureRoad(), TextureRoad(TextureRoadParams(track_age=0)))):
        width = 7.2
        assert np.allclose(core.track.centre(ctx, width), 0.0)
        first = core.detect(img, cal, ctx)
        assert np.array_equal(off.detect(img, cal, ctx).fits[0].coeffs, first.fits[0].coeffs)
        c = core.track.centre(ctx, width)
        assert abs(np.polyval(c, 10.0) + 1.8) < 0.5, c  # the road centre: 1.8 m left
        assert np.allclose(off.track.centre(ctx, width), 0.0)
