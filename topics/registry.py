"""The one table of every topic: the single source of truth for the launcher, the recorder,
`dexlaunch ps` and every reader (DESIGN.md "Packages", `topics/`).

A key may hold `*` for one chunk (a camera id, a detector name); `lookup()` resolves a concrete
key to its entry. Read timeouts follow thesis 8.2.1: a dropped sensor costs only its own data.

Add a topic here, and only here, when a module needs a new one.
"""

from __future__ import annotations

from dataclasses import dataclass

from topics import messages as m


@dataclass(frozen=True)
class TopicSpec:
    key: str  # Zenoh key expression; `*` matches one chunk
    model: type[m.Message]
    rate_hz: float  # expected publish rate, for `ps` and the recorder (0 = event-driven)
    timeout_s: float  # default read timeout of a latest-value reader
    logged: bool = True  # recorded by default
    ground_truth: bool = False  # simulation only; no module may read it
    latest_only: bool = False  # big payloads: readers keep only the newest (frames)
    description: str = ""


TOPICS: tuple[TopicSpec, ...] = (
    TopicSpec("dex/camera/*/frame", m.CameraFrame, 15.0, 0.25, latest_only=True,
              description="raw camera image, YUV422 or BGR (thesis 4.2)"),
    TopicSpec("dex/lidar/*/scan", m.LidarScan, 75.0, 0.1,
              description="LMS291-S14 range + reflectivity scan (thesis 4.3)"),
    TopicSpec("dex/detect/*/lines", m.LineReport, 10.0, 0.3,
              description="candidate lines of one road detector (thesis 6, 7)"),
    TopicSpec("dex/tracker/context", m.RoadContext, 10.0, 0.5,
              description="predicted lines and road knowledge for the detectors (thesis 8.4)"),
    TopicSpec("dex/tracker/output", m.TrackerOutput, 10.0, 0.3,
              description="Road Tracker centreline and confidence (thesis 8)"),
    TopicSpec("dex/lane/description", m.LaneDescription, 10.0, 0.3,
              description="Lane Observer path, points 1 m apart (thesis 9, 5.2.2)"),
    TopicSpec("dex/vehicle/state", m.PhysicalState, 50.0, 0.1,
              description="physical state from the vehicle controller (Appendix C)"),
    TopicSpec("dex/vehicle/breadcrumbs", m.Breadcrumbs, 10.0, 0.5,
              description="path sent to the vehicle controller over UDP (thesis 5.2.2)"),
    TopicSpec("dex/route/localization", m.RouteLocalization, 10.0, 0.5,
              description="Route Observer position on the RNDF (thesis 5.1)"),
    TopicSpec("dex/route/plan", m.RoutePlan, 1.0, 5.0,
              description="Route Planner lane sequence (thesis 5.1)"),
    TopicSpec("dex/route/observation_lane", m.ObservationLane, 10.0, 0.5,
              description="lane to observe with its a priori map (thesis 9.1)"),
    TopicSpec("dex/status/*", m.ModuleStatus, 1.0, 3.0,
              description="module status and heartbeat, 1 Hz"),
    TopicSpec("dex/clock", m.Clock, 100.0, 0.5, logged=False,
              description="log time during playback"),
    TopicSpec("dex/control/log", m.LogControl, 0.0, 0.0, logged=False,
              description="start/stop every recorder of the session (thesis 5.1 batches)"),
    TopicSpec("dex/control/launch", m.LaunchControl, 0.0, 0.0, logged=False,
              description="attach/release a module's slot (dexlaunch attach)"),
    TopicSpec("dex/truth/pose", m.TruePose, 50.0, 0.2, ground_truth=True,
              description="simulator: true vehicle pose"),
    TopicSpec("dex/truth/lanes", m.TrueLanes, 10.0, 0.5, ground_truth=True,
              description="simulator: true lane lines in the true local frame"),
)


def _matches(pattern: str, key: str) -> bool:
    p, k = pattern.split("/"), key.split("/")
    return len(p) == len(k) and all(a == "*" or a == b for a, b in zip(p, k, strict=True))


class UnknownTopic(KeyError):
    """No entry for a key; `args` are (key,) or (key, reason) when the key itself is malformed."""

    def __str__(self) -> str:
        if len(self.args) > 1:
            return f"bad topic key {self.args[0]!r}: {self.args[1]}"
        known = ", ".join(t.key for t in TOPICS)
        return f"unknown topic {self.args[0]!r}; known topics: {known}"


FORBIDDEN = "?#$"  # Zenoh refuses '?' and '#' in keys; '$' starts its sub-chunk wildcards


def key_problem(key: str) -> str:
    """Why Zenoh would refuse `key` as one of our topics, or ''."""
    bad = sorted({c for c in key if c in FORBIDDEN})
    if bad:
        return "it holds " + " and ".join(repr(c) for c in bad) + ", which topic keys may not"
    if "" in key.split("/"):
        return "it has an empty chunk (a leading, trailing or doubled '/')"
    return ""


def lookup(key: str) -> TopicSpec:
    """The registry entry of a concrete key (or of a pattern that is itself an entry).

    A key Zenoh would refuse (holding '?', '#' or '$', or an empty chunk) is an UnknownTopic
    with that reason, so a command says so before it opens a session.
    """
    problem = key_problem(key)
    if problem:
        raise UnknownTopic(key, problem)
    for spec in TOPICS:
        if spec.key == key or _matches(spec.key, key):
            return spec
    raise UnknownTopic(key)


def concrete(pattern: str, instance: str) -> str:
    """Fill the `*` of a pattern: concrete("dex/camera/*/frame", "front_center")."""
    if pattern.count("*") != 1:
        raise ValueError(f"{pattern!r} has no single '*' to fill")
    return pattern.replace("*", instance)
