"""Putting played messages back on the bus, and the log-time clock (thesis 5.1 playback).

Frames are split again into pixels + header attachment (logs/payload.py), so live subscribers
decode them exactly as a camera's (topics/bus/wire.py decode_sample).
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import zenoh

from logs.payload import split
from logs.reader import Record
from topics import codec
from topics.messages import Clock

CLOCK_KEY = "dex/clock"
CLOCK_HZ = 100.0


class BusSender:
    def __init__(self, session: zenoh.Session) -> None:
        self.session = session
        self._pubs: dict[str, zenoh.Publisher] = {}
        #: Whether any put had a subscriber: playing to nobody is worth a warning.
        self.reached = False

    def prepare(self, rec: Record) -> tuple[zenoh.Publisher, bytes, bytes | None]:
        """The publisher and the bytes to put, made before the message is due."""
        pub = self._pubs.get(rec.topic)
        if pub is None:
            pub = self.session.declare_publisher(
                rec.topic, congestion_control=zenoh.CongestionControl.BLOCK)
            self._pubs[rec.topic] = pub
        payload, attachment = split(rec.data)
        return pub, payload, attachment

    def send(self, prepared: tuple[zenoh.Publisher, bytes, bytes | None]) -> None:
        pub, payload, attachment = prepared
        if not self.reached:  # asked only until the first subscriber is seen
            self.reached = bool(pub.matching_status.matching)
        if attachment is None:
            pub.put(payload)
        else:
            pub.put(payload, attachment=attachment)

    def close(self) -> None:
        for pub in self._pubs.values():
            pub.undeclare()
        self._pubs.clear()


class ClockThread:
    """Publishes `Clock(stamp=log time)` at 100 Hz while playback runs."""

    def __init__(self, session: zenoh.Session, now: Callable[[], tuple[int, float, bool]]) -> None:
        self._pub = session.declare_publisher(CLOCK_KEY)
        self._now = now
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="log-clock", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(1.0 / CLOCK_HZ):
            stamp, rate, paused = self._now()
            self._pub.put(codec.encode(Clock(stamp=stamp, source="dexlaunch play", rate=rate,
                                             paused=paused)))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        self._pub.undeclare()
