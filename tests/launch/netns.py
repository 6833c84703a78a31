"""Two network namespaces joined by a veth pair: two "computers" on one machine.

Addresses in 10.x are used only inside the namespaces this creates (and removes).
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass


@dataclass
class NetnsPair:
    a: str
    b: str
    addr_a: str
    addr_b: str


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True, timeout=10)


def unavailable() -> str:
    """Why namespaces cannot be made here, or '' when they can."""
    probe = f"dexprobe{os.getpid()}"
    try:
        _ip("netns", "add", probe)
    except (OSError, subprocess.CalledProcessError, subprocess.TimeoutExpired) as exc:
        err = getattr(exc, "stderr", "") or str(exc)
        return f"`ip netns add` is not allowed here: {err.strip()}"
    _ip("netns", "del", probe)
    return ""


@contextmanager
def netns_pair() -> Iterator[NetnsPair]:
    tag = f"{os.getpid() % 10000}{os.urandom(1).hex()}"
    a, b = f"dexa{tag}", f"dexb{tag}"
    octet = 16 + os.getpid() % 200
    pair = NetnsPair(a, b, f"10.231.{octet}.1", f"10.231.{octet}.2")
    made: list[str] = []
    try:
        for ns in (a, b):
            _ip("netns", "add", ns)
            made.append(ns)
        _ip("link", "add", f"va{tag}", "type", "veth", "peer", "name", f"vb{tag}")
        _ip("link", "set", f"va{tag}", "netns", a)
        _ip("link", "set", f"vb{tag}", "netns", b)
        for ns, dev, addr in ((a, f"va{tag}", pair.addr_a), (b, f"vb{tag}", pair.addr_b)):
            _ip("-n", ns, "addr", "add", f"{addr}/24", "dev", dev)
            _ip("-n", ns, "link", "set", dev, "up")
            _ip("-n", ns, "link", "set", "lo", "up")
        yield pair
    finally:
        for ns in made:  # deleting a namespace deletes its end of the veth, and so the pair
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=10)
