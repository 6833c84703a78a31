"""Small modules the runtime tests launch as real processes."""

from __future__ import annotations

from pydantic import BaseModel

from topics.messages import LineFit, LineReport
from topics.runtime import Module


class TickerParams(BaseModel):
    model_config = {"extra": "forbid"}
    rate_hz: float = 20.0
    offset: float = 0.0
    context_optional: bool = False


class Ticker(Module):
    """Publishes a LineReport at `rate_hz`; echoes the newest context's lane width into `c`."""

    Params = TickerParams

    async def setup(self) -> None:
        self.out = self.output("dex/detect/ticker/lines")
        self.ctx = self.input("dex/tracker/context", optional=self.params.context_optional)
        self.n = 0
        self.every(1.0 / self.params.rate_hz, self.step)

    def step(self) -> None:
        self.n += 1
        ctx = self.ctx.get()
        c = self.params.offset + (ctx.lane_width if ctx is not None else 0.0)
        self.out.put(LineReport(stamp=self.clock.now_ns(), source=self.name, fits=[
            LineFit(a=0, b=0, c=c, confidence=1.0, valid_length=float(self.n))]))


class RelayParams(BaseModel):
    model_config = {"extra": "forbid"}
    optional: bool = False


class Relay(Module):
    """Republishes each ticker report from a handler (`on`), and listens to the log control
    events (a topic with no read timeout)."""

    Params = RelayParams

    async def setup(self) -> None:
        self.out = self.output("dex/detect/relay/lines")
        self.on("dex/detect/ticker/lines", self.relay, optional=self.params.optional)
        self.on("dex/control/log", lambda _msg: None)

    def relay(self, msg: LineReport) -> None:
        self.out.put(LineReport(stamp=msg.stamp, source=self.name, fits=msg.fits))
