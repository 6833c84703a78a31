"""The ground raster of a scenario, built once and kept on disk (memory-mapped, so five camera
processes share one copy through the page cache). The key covers the scenario, the RNDF's bytes
and the generator version; a lock file makes concurrent starters build it only once.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from hal.sim.ground import GroundBuilder, GroundRaster, RasterGeometry
from hal.sim.world import World

VERSION = 6  # bump when the drawing changes
_CODE = ("ground.py", "textures.py", "world.py", "presets.py", "distortion.py")


def cache_dir() -> Path:
    return Path(os.environ.get("DEXTER_SIM_CACHE", Path.home() / ".cache" / "dexter_sim"))


def cache_key(world: World) -> str:
    sc = world.scenario
    rndf = sc.resolve(sc.rndf).read_bytes()
    blob = json.dumps({"v": VERSION, "scenario": sc.model_dump(mode="json", exclude={"duration", "speed", "gps",
                       "map_error", "start", "cameras", "lidar"})}, sort_keys=True).encode()
    # The drawing code is part of the key, so an edited generator never serves a stale raster.
    code = b"".join((Path(__file__).parent / f).read_bytes() for f in _CODE)
    return hashlib.sha256(blob + rndf + code).hexdigest()[:20]


def load_ground(world: World, directory: Path | None = None) -> GroundRaster:
    """The scenario's ground, from the cache or built now (and cached)."""
    d = directory or cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    key = cache_key(world)
    meta_path = d / f"{key}.json"
    with open(d / f"{key}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not meta_path.exists():
            raster = GroundBuilder(world).build()
            for name, arr in (("bgr", raster.bgr), ("refl", raster.reflectivity)):
                tmp = d / f"{key}.{name}.tmp.npy"
                np.save(tmp, arr)
                tmp.replace(d / f"{key}.{name}.npy")
            meta = {"geometry": raster.geometry.__dict__, "far_color": list(raster.far_color)}
            tmp = d / f"{key}.json.tmp"
            tmp.write_text(json.dumps(meta))
            tmp.replace(meta_path)
            return raster
    meta = json.loads(meta_path.read_text())
    geo = RasterGeometry(**meta["geometry"])
    bgr = np.load(d / f"{key}.bgr.npy", mmap_mode="r")
    refl = np.load(d / f"{key}.refl.npy", mmap_mode="r")
    return GroundRaster(geo, bgr, refl, tuple(meta["far_color"]))  # type: ignore[arg-type]
