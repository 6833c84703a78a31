"""A module whose import starts a thread (as cv2's bundled OpenBLAS did): forking from a
process that imported it is not safe."""

from __future__ import annotations

import threading
import time

from topics.runtime import Module

threading.Thread(target=lambda: time.sleep(3600), daemon=True, name="import-time").start()


class Threaded(Module):
    async def setup(self) -> None:
        pass
