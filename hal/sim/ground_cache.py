"""The ground raster of a scenario, built once and kept on disk (memory-mapped, so five camera
processes share one copy through the page cache). The key covers the scenario, the RNDF's and
the MDF's bytes and the generator version; a lock file makes concurrent starters build it only
once, and a starter waits for another's build at most `LOCK_TIMEOUT_S`.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import time
from pathlib import Path

import numpy as np

from hal.sim.ground import GroundBuilder, GroundRaster, RasterGeometry
from hal.sim.world import World

VERSION = 6  # bump when the drawing changes
_CODE = ("ground.py", "textures.py", "world.py", "presets.py", "distortion.py")
LOCK_TIMEOUT_S = 120.0  # a build takes 2-5 s; far longer means the builder is stuck


class GroundCacheError(RuntimeError):
    """The cache cannot be used (its folder, or a lock another process holds); says which."""


def cache_dir() -> Path:
    return Path(os.environ.get("DEXTER_SIM_CACHE", Path.home() / ".cache" / "dexter_sim"))


def cache_key(world: World) -> str:
    sc = world.scenario
    rndf = sc.resolve(sc.rndf).read_bytes()
    # The MDF is named by path in the scenario; its bytes decide the route, so the raster's area.
    mdf = sc.resolve(sc.route.mdf).read_bytes() if sc.route.mdf else b""
    blob = json.dumps({"v": VERSION, "scenario": sc.model_dump(mode="json", exclude={"duration", "speed", "gps",
                       "map_error", "start", "cameras", "lidar"})}, sort_keys=True).encode()
    # The drawing code is part of the key, so an edited generator never serves a stale raster.
    code = b"".join((Path(__file__).parent / f).read_bytes() for f in _CODE)
    parts = (blob, rndf, hashlib.sha256(mdf).digest(), code)  # lengths fixed or hashed: no ambiguity
    return hashlib.sha256(b"".join(parts)).hexdigest()[:20]


def _lock(lock, path: Path, timeout: float) -> None:
    """flock, waiting at most `timeout` s (a stuck builder must not hang every camera)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            if time.monotonic() >= deadline:
                raise GroundCacheError(f"{path}: held by another process for {timeout:g} s (a ground build that "
                                       "is stuck?); stop that process and try again") from None
            time.sleep(0.1)


def load_ground(world: World, directory: Path | None = None, lock_timeout: float = LOCK_TIMEOUT_S) -> GroundRaster:
    """The scenario's ground, from the cache or built now (and cached)."""
    d = directory or cache_dir()
    key = cache_key(world)
    meta_path = d / f"{key}.json"
    try:
        d.mkdir(parents=True, exist_ok=True)
        lock = open(d / f"{key}.lock", "w")  # noqa: SIM115 (closed by the with below)
    except OSError as exc:
        raise GroundCacheError(f"cannot use the ground cache folder {d} (set by DEXTER_SIM_CACHE, default "
                               f"~/.cache/dexter_sim): {exc.strerror or exc}") from None
    with lock:
        _lock(lock, d / f"{key}.lock", lock_timeout)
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
