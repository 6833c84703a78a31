"""VehicleBridge: the bus end of the UDP vehicle link (thesis 5.1, 5.2.2).

Every message on dex/vehicle/breadcrumbs goes out as one breadcrumbs datagram to the Vehicle
Controller; every physical-state datagram from it is published on dex/vehicle/state. Only the
configured peers are heard; malformed, oversized, unknown-version and unknown-type datagrams
are dropped and counted (the counts are in the module's status message every second).
A trail the controller would refuse (checked by the protocol's own decoder rules) is not sent:
it is counted as unsendable, its reason is in the status message, and it is logged at most
once a second.

Run: python -m topics.runtime hal.vehicle.bridge:VehicleBridge --params
     '{"listen": "127.0.0.1:47001", "controller": "127.0.0.1:47000"}'
"""

from __future__ import annotations

import logging
import time

from pydantic import BaseModel, Field

from hal.vehicle.checks import AddrField, SendAddrField, bind_failed
from hal.vehicle.convert import breadcrumbs_to_wire, state_from_wire
from hal.vehicle.link import Link, Received, parse_addr
from hal.vehicle.protocol import MsgType, ProtocolError, encode_breadcrumbs
from topics.messages import Breadcrumbs
from topics.runtime import Module

log = logging.getLogger("hal.vehicle")
#: Least time between two log lines about unsendable trails (a bad detector sends 10 a second).
_LOG_PERIOD_S = 1.0


class BridgeParams(BaseModel):
    model_config = {"extra": "forbid"}

    listen: AddrField = Field("127.0.0.1:47001", description="host:port the physical state arrives on (port 0: a free one)")
    controller: SendAddrField = Field("127.0.0.1:47000", description="host:port of the vehicle controller")
    peers: list[AddrField] = Field(default_factory=list, description="accepted senders (port 0: any); default: controller")





class VehicleBridge(Module):
    Params = BridgeParams

    async def setup(self) -> None:
        p: BridgeParams = self.params
        controller = parse_addr(p.controller)
        peers = [parse_addr(a) for a in p.peers] or [controller]
        self.unsendable = 0
        self.unsendable_reason = ""
        self._logged_at = -_LOG_PERIOD_S  # monotonic time of the last unsendable log line
        self._unlogged = 0  # unsendable trails since then
        self.state_out = self.output("dex/vehicle/state")
        self.link = Link(parse_addr(p.listen), controller, peers, [MsgType.STATE], self._on_state)
        try:
            await self.link.open()
        except OSError as exc:
            bind_failed(log, self.name, p.listen, exc)
        self.on("dex/vehicle/breadcrumbs", self._on_breadcrumbs)
        self.every(1.0, self._report)

    def _on_breadcrumbs(self, msg: Breadcrumbs) -> None:
        wire = breadcrumbs_to_wire(msg)
        try:
            self.link.send_encoded(lambda seq: encode_breadcrumbs(wire, seq))
        except ValueError as exc:  # a trail the controller would drop as malformed: never send it
            self._unsendable(exc.reason if isinstance(exc, ProtocolError) else str(exc))

    def _unsendable(self, reason: str) -> None:
        self.unsendable += 1
        self.unsendable_reason = reason
        self._unlogged += 1
        now = time.monotonic()
        if now - self._logged_at >= _LOG_PERIOD_S:
            log.warning("%s: %d breadcrumbs trail(s) not sent, last: %s", self.name, self._unlogged, reason)
            self._logged_at, self._unlogged = now, 0

    def _on_state(self, got: Received) -> None:
        self.state_out.put(state_from_wire(got.message, source=self.name))

    def _report(self) -> None:
        self.message = (self.link.stats.summary()
                        + (f", unsendable {self.unsendable} (last: {self.unsendable_reason})"
                           if self.unsendable else ""))

    async def teardown(self) -> None:
        link: Link | None = getattr(self, "link", None)  # None if setup stopped before making it
        if link is not None:
            link.close()
