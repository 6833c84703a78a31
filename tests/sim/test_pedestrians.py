"""Pedestrians: placed deterministically, drawn upright where they stand."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hal.sim.ground import GroundBuilder
from hal.sim.pedestrians import HEIGHT, Pedestrian, place_pedestrians
from hal.sim.render import CameraRenderer, vehicle_to_world
from hal.sim.rig import cameras
from tests.sim.worlds import straight_world


def test_placement_is_seeded(tmp_path: Path) -> None:
    world = straight_world(tmp_path, "quad", pedestrians=12)
    a, b = place_pedestrians(world), place_pedestrians(world)
    assert len(a) == 12 and all(np.array_equal(x.en, y.en) for x, y in zip(a, b, strict=True))


def test_a_person_ahead_covers_the_pixels_between_feet_and_head(tmp_path: Path) -> None:
    world = straight_world(tmp_path, "quad", start={"s": 10.0})
    ground = GroundBuilder(world, textured=False).build()
    e, n, h = world.start_pose()
    spot = (vehicle_to_world(e, n, h) @ np.array([0.0, 15.0, 1.0]))[:2]  # 15 m straight ahead
    person = Pedestrian(spot, (200, 30, 200))
    rig = cameras(world.scenario)["front_center"]
    plain = CameraRenderer(rig, ground, world.scenario.lighting, 1, auto_exposure=False, noise=False)
    with_person = CameraRenderer(rig, ground, world.scenario.lighting, 1, auto_exposure=False, noise=False,
                                 pedestrians=[person])
    a, b = plain.render_clean(e, n, h), with_person.render_clean(e, n, h)
    mid = plain.camera.project(np.array([[0.0, 15.0, HEIGHT * 0.4]]))[0]
    i, j = int(round(mid[0])), int(round(mid[1]))
    assert tuple(b[j, i]) == (200, 30, 200) and tuple(a[j, i]) != (200, 30, 200)
    assert (np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > 0).mean() < 0.02  # only the figure changed
