"""Fixtures of the vehicle tests: a bus session on a free loopback port."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.conftest import free_port
from topics.bus import Bus, BusConfig


@pytest.fixture
def hub() -> Iterator[tuple[Bus, str]]:
    """A bus session listening on a free loopback port; module processes connect to it."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(listen=[ep]))
    yield bus, ep
    bus.close()
