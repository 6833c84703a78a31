"""The part of `file:` and `images:` cameras that turns a recording into a live camera:
release frames on their schedule (drift-free, hal.camera.pacing.Pacer), number and stamp them.
"""

from __future__ import annotations

import threading
import time
from abc import ABC, abstractmethod

import numpy as np

from hal.camera.base import CameraInfo
from hal.camera.errors import (
    BadFrame,
    CameraDisconnected,
    EndOfStream,
    FrameNotDue,
    TruncatedRecording,
)
from hal.camera.files.timeline import Timeline
from hal.camera.files.timestamps import INT64_MAX
from hal.camera.frame import Frame
from hal.camera.pacing import Pacer
from hal.camera.spec import CameraSpec
from topics.messages import PixelEncoding


class CloseSignal:
    """Set once, from any thread, to end a `wait` at once.

    A held lock that `set` releases: waiting on it costs one futex wait. A threading.Event
    waits through a Condition (two more locks and Python code): 76 against 50 us of CPU a wait
    on our 2-core VM, once a frame. time.sleep (41 us) could not be cut short by close().
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._lock.acquire()

    def wait(self, timeout_s: float) -> bool:
        """True when set (now or during the wait), False after `timeout_s`."""
        # Lock.acquire refuses (OverflowError) a timeout beyond threading.TIMEOUT_MAX.
        if not self._lock.acquire(True, min(max(0.0, timeout_s), threading.TIMEOUT_MAX)):
            return False
        self._release()  # leave it set for the next wait
        return True

    def set(self) -> None:
        self._release()

    def _release(self) -> None:
        try:
            self._lock.release()
        except RuntimeError:
            pass  # already set


class PlaybackCamera(ABC):
    """Plays `timeline` frames; subclasses decode frame `index` in `_load` (BGR, h x w x 3).

    `_load` raises BadFrame for a frame to skip (counted in `bad_frames`, its reason in
    `last_bad`), and TruncatedRecording where a file cut short ends: after frames did decode,
    the recording ends there (`truncation` says where), or with `loop` plays 0 .. index-1.

    stamps: "live" stamps each frame with the wall-clock time it was due (what a live camera's
    driver would report); "recorded" stamps it with the sidecar's capture time.
    """

    def __init__(self, spec: CameraSpec, timeline: Timeline, loop: bool, pace: bool, stamps: str) -> None:
        self.spec = spec
        self.timeline = timeline
        self.loop = loop
        self.pace = pace
        self.stamps = stamps
        self.dropped = 0
        self.bad_frames = 0  # frames skipped because they cannot be decoded
        self.last_bad = ""
        self.truncation = ""  # where a file cut short ended the recording
        self.k = 0
        self.pacer = Pacer(late_ns=timeline.period_ns)
        self._closed = CloseSignal()
        self._pending: tuple[int, np.ndarray] | None = None  # frame k, decoded, not yet due
        self.info = CameraInfo(0, 0, timeline.fps, PixelEncoding.BGR8, description=spec.text)

    @abstractmethod
    def _load(self, index: int) -> np.ndarray: ...

    def _rewind(self) -> None:  # noqa: B027 - optional hook, most recordings need nothing
        """Called before a loop starts again at index 0."""

    def read(self, timeout_s: float = 1.0) -> Frame:
        """Frame k when it is due; FrameNotDue if that is more than `timeout_s` away (the
        frame is kept for the next read)."""
        self._check_end()
        if self._pending is None or self._pending[0] != self.k:
            img = self._decode_next()
            self._pending = (self.k, img)
        img = self._pending[1]
        due_ns = time.monotonic_ns()
        if self.pace:
            rel = self.pacer.release(self.timeline.offset_ns(self.k), time.monotonic_ns())
            limit_s = timeout_s if timeout_s == timeout_s else 0.0  # NaN: no wait
            # Wait on the close signal, not sleep, so close() ends a long wait at once.
            if rel.wait_ns and self._closed.wait(min(rel.wait_ns / 1e9, limit_s)):
                raise EndOfStream(f"camera {self.spec.text}: closed")
            if rel.wait_ns / 1e9 > limit_s:
                raise FrameNotDue(f"camera {self.spec.text}: no frame within {timeout_s:g} s "
                                  f"(frame {self.k} of the recording is due "
                                  f"{rel.wait_ns / 1e9:.3g} s after the read)")
            due_ns = rel.due_ns
        recorded = self.timeline.recorded_stamp_ns(self.k)
        if self.stamps == "recorded" and recorded is not None:
            stamp = recorded
        else:
            stamp = due_ns + (time.time_ns() - time.monotonic_ns())
        sequence = self.timeline.sequence(self.k)
        if max(sequence, stamp) > INT64_MAX:
            # Each loop raises the numbers; the bus carries int64, so the recording ends here.
            raise EndOfStream(f"camera {self.spec.text}: recording ends at frame {self.k}: looping "
                              f"on would take its sequence or stamp beyond int64")
        frame = Frame(img, PixelEncoding.BGR8, stamp, sequence)
        self._pending = None
        self.k += 1
        return frame

    def close(self) -> None:
        self._closed.set()

    def _check_end(self) -> None:
        if self.k >= self.timeline.n and not self.loop:
            raise EndOfStream(self.truncation or
                              f"camera {self.spec.text}: end of recording after {self.k} frames")

    def _decode_next(self) -> np.ndarray:
        """Frame k decoded; frames that cannot be decoded are skipped (k moves on past them)."""
        skipped = 0
        while True:
            index = self.timeline.index(self.k)
            if index == 0 and self.k > 0:
                self._rewind()
            try:
                return self._load(index)
            except BadFrame as exc:
                self.bad_frames += 1
                self.last_bad = str(exc)
                skipped += 1
                if skipped >= self.timeline.n:  # a whole lap and nothing decodes
                    raise CameraDisconnected(f"camera {self.spec.text}: no frame of the recording "
                                             f"decodes; last: {exc}") from None
                self.k += 1
                self._check_end()
            except TruncatedRecording as exc:
                if index == 0 or self.k != index:
                    raise  # nothing decoded yet, or the file changed in a later lap: reopen
                self.truncation = (f"camera {self.spec.text}: recording ends at frame {index} "
                                   f"of {self.timeline.n}: {exc.reason}")
                self.timeline = self.timeline.truncated(index)
                self._check_end()  # without loop: the end; with loop: on from frame 0
