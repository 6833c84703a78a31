"""A client session to a launcher's router, for `ps` and `attach`, with a plain error."""

from __future__ import annotations

from topics.bus import Bus, BusConfig


class NoLauncher(RuntimeError):
    pass


def open_client(connect: list[str]) -> Bus:
    """A client-mode bus on the first reachable launcher; NoLauncher says which were tried."""
    try:
        return Bus(BusConfig(mode="client", listen=[], connect=connect))
    except Exception as exc:  # noqa: BLE001 - zenoh.ZError; turn it into a sentence
        raise NoLauncher(f"no launcher reachable at {', '.join(connect)}: is `dexlaunch up` "
                         f"running there? ({str(exc).split(' at /')[0]})") from None
