"""Zenoh session configuration (DESIGN.md "Bus semantics", notes/zenoh.md "Configuration").

Peer mode on explicit endpoints, multicast scouting off unless asked for, a short lease so a
frozen peer is seen gone in about a second, and `scouting/delay` 0 so `open()` is fast.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

import zenoh

#: Environment variable through which the launcher hands its modules their bus config (JSON).
ENV_BUS = "DEX_BUS"


@dataclass
class BusConfig:
    mode: str = "peer"  # "peer", "router" (a launcher) or "client"
    listen: list[str] = field(default_factory=lambda: ["tcp/127.0.0.1:0"])
    connect: list[str] = field(default_factory=list)
    multicast: bool = False
    gossip: bool = True
    shm: bool = True  # Zenoh's shared-memory transport between peers on one host
    lease_ms: int = 1000  # a frozen peer is seen gone after about one lease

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
        c = zenoh.Config()
        c.insert_json5("mode", json.dumps(self.mode))
        c.insert_json5("listen/endpoints", json.dumps(self.listen))
        c.insert_json5("connect/endpoints", json.dumps(self.connect))
        c.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast))
        c.insert_json5("scouting/gossip/enabled", json.dumps(self.gossip))
        c.insert_json5("scouting/delay", "0")
        c.insert_json5("transport/link/tx/lease", str(self.lease_ms))
        c.insert_json5("transport/shared_memory/enabled", json.dumps(self.shm))
        if self.connect:
            # Retry quietly instead of failing when a peer starts a moment later.
            c.insert_json5("connect/timeout_ms", "2000")
            c.insert_json5("connect/exit_on_failure", "false")
        return c


def open_session(config: BusConfig | None = None) -> zenoh.Session:
    cfg = config or BusConfig.from_env()
    return zenoh.open(cfg.zenoh_config())

