"""Zenoh session configuration (DESIGN.md "Bus semantics", notes/zenoh.md "Configuration").

Peer mode on explicit endpoints, multicast scouting off unless asked for, `scouting/delay` 0 so
`open()` is fast, and a 1 s lease so a frozen peer is seen gone within a second (measured with
SIGSTOP: 0.5-0.9 s; a crashed one in milliseconds: its sockets close).

What a module process costs while idle is mostly Zenoh waking up: on this 2-core VM a thread
wake-up costs about 40 us of CPU, and each link to another peer wakes both ends for every
keep-alive (lease / keep_alive apart, sent only when the link carries nothing else). Gossip links
every peer on a host to every other, so that cost grows with the number of modules:
- the lease is 1 s with 2 keep-alives a lease (Zenoh advises 4): a keep-alive every 0.5 s, as
  with the 2 s lease and 4 keep-alives used before, so the same idle CPU (2.6-3.0 against
  2.5-3.2 ms/s per peer among 6), while a frozen peer is seen gone within about a second, as
  `dexlaunch ps` should (the 2 s lease took 1.5-1.9 s). A link drops only when nothing arrives
  for most of a lease; over loopback TCP a keep-alive is never lost, only late, and 8 busy
  peers on a machine at load 13-16 lost no link in 60 s;
- Zenoh runs on two threads (`ZENOH_RUNTIME`, `RUNTIME` below: rx, and one worker for the
  rest) instead of six threads in five runtimes, so a keep-alive is one wake-up, not a hand-off
  between threads; rx apart so that a slow subscriber cannot hold up the keep-alives.
"""

from __future__ import annotations

import json
import os
from collections.abc import MutableMapping
from dataclasses import dataclass, field

import zenoh

#: Environment variable through which the launcher hands its modules their bus config (JSON).
ENV_BUS = "DEX_BUS"

#: zenoh-runtime reads this (RON) once per process, when the first session starts its runtimes.
ENV_ZENOH_RUNTIME = "ZENOH_RUNTIME"
#: Zenoh's runtimes on two threads: rx (reading links, delivering samples) on one, and app, acc,
#: tx and net (keep-alives among them) handed to the other, instead of six threads in five
#: runtimes. Measured on 2 cores, six idle peers each linked to the others, all on one thread:
#: 5.8 -> 4.1 ms CPU/s per idle process (lease 1 s), wake-ups a second about halved.
#: rx has a thread of its own because a subscriber whose callbacks fall behind makes the rx task
#: wait for room in the callback's channel without yielding, and on a shared thread that held up
#: the keep-alives too: after one lease (1 s) the link was closed as expired ("RX task failed:
#: expired after 1000 milliseconds"), and everything sent on it meanwhile was lost silently,
#: congestion control BLOCK or not. A callback 5 ms slow, 2000 samples from another process:
#: 2 of 8 runs lost 100-300 samples on one thread, 11 of 11 lost nothing with rx apart
#: (tests/bus/test_slow_subscriber.py). Python callbacks do not run on these threads:
#: zenoh-python gives each subscriber a thread of its own (measured: two subscribers, two
#: callback threads, whether their samples came from one process or two), so callbacks of
#: different subscribers run concurrently (ours take a lock: topics/bus/subscriber.py) and one
#: subscriber's samples stay in order.
RUNTIME = ("(app: (worker_threads: 1), acc: (handover: app), tx: (handover: app), "
           "rx: (worker_threads: 1), net: (handover: app))")


@dataclass
class BusConfig:
    mode: str = "peer"  # "peer", "router" (a launcher) or "client"
    listen: list[str] = field(default_factory=lambda: ["tcp/127.0.0.1:0"])
    connect: list[str] = field(default_factory=list)
    multicast: bool = False
    gossip: bool = True
    shm: bool = True  # Zenoh's shared-memory transport between peers on one host
    lease_ms: int = 1000  # a frozen peer is seen gone after one half to one lease
    keep_alive: int = 2  # keep-alives a lease on an idle link

    def to_json(self) -> str:
        return json.dumps(self.__dict__)

    @classmethod
    def from_json(cls, text: str) -> BusConfig:
        return cls(**json.loads(text))

    @classmethod
    def from_env(cls, default: BusConfig | None = None) -> BusConfig:
        text = os.environ.get(ENV_BUS)
        if text:
            return cls.from_json(text)
        return default or cls()

    def zenoh_config(self) -> zenoh.Config:
        if self.mode not in ("peer", "router", "client"):
            raise ValueError(f"bus mode must be peer, router or client, not {self.mode!r}")
        if self.keep_alive < 1 or self.lease_ms < self.keep_alive:
            raise ValueError(f"bus lease_ms {self.lease_ms} with keep_alive {self.keep_alive}: "
                             "need keep_alive >= 1 and lease_ms >= keep_alive")
        c = zenoh.Config()
        c.insert_json5("mode", json.dumps(self.mode))
        c.insert_json5("listen/endpoints", json.dumps(self.listen))
        c.insert_json5("connect/endpoints", json.dumps(self.connect))
        c.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast))
        c.insert_json5("scouting/gossip/enabled", json.dumps(self.gossip))
        c.insert_json5("scouting/delay", "0")
        c.insert_json5("transport/link/tx/lease", str(self.lease_ms))
        c.insert_json5("transport/link/tx/keep_alive", str(self.keep_alive))
        c.insert_json5("transport/shared_memory/enabled", json.dumps(self.shm))
        if self.connect:
            # Retry quietly instead of failing when a peer starts a moment later.
            c.insert_json5("connect/timeout_ms", "2000")
            c.insert_json5("connect/exit_on_failure", "false")
        return c


def default_runtime(env: MutableMapping[str, str] | None = None) -> None:
    """Give this process (or the environment `env` of one to start) RUNTIME unless
    ZENOH_RUNTIME is already set.

    It only takes effect before the process's first session: zenoh-runtime reads the variable
    when it first builds a runtime (at `zenoh.open`, not at import), so a zygote that imported
    zenoh but opened nothing still forks children that get it. An empty value would make Zenoh
    panic, so it counts as unset. Children started later inherit the value.
    """
    env = os.environ if env is None else env
    if not env.get(ENV_ZENOH_RUNTIME):
        env[ENV_ZENOH_RUNTIME] = RUNTIME


def open_session(config: BusConfig | None = None) -> zenoh.Session:
    cfg = config or BusConfig.from_env()
    default_runtime()
    return zenoh.open(cfg.zenoh_config())
