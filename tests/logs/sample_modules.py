"""A small module the replay tests run: event-driven and periodic, with a latest-value input."""

from __future__ import annotations

from pydantic import BaseModel

from topics.messages import LineFit, LineReport
from topics.runtime import Module


class ScalerParams(BaseModel):
    model_config = {"extra": "forbid"}
    gain: float = 2.0
    rate_hz: float = 10.0


class Scaler(Module):
    """For each report on dex/detect/peer/lines: the same fits with `c` times `gain`, stamped
    with the input's stamp (so live and replayed outputs agree). At `rate_hz`: a summary whose
    `c` is the newest context's lane width (0 when that input is stale) plus the reports seen."""

    Params = ScalerParams

    async def setup(self) -> None:
        self.out = self.output("dex/detect/scaled/lines")
        self.summary = self.output("dex/detect/summary/lines")
        self.ctx = self.input("dex/tracker/context")
        self.seen = 0
        self.on("dex/detect/peer/lines", self.on_report)
        self.every(1.0 / self.params.rate_hz, self.step)

    def on_report(self, msg: LineReport) -> None:
        self.seen += 1
        g = self.params.gain
        self.out.put(LineReport(stamp=msg.stamp, source=self.name, fits=[
            f.model_copy(update={"c": f.c * g}) for f in msg.fits]))

    def step(self) -> None:
        ctx = self.ctx.get()
        width = ctx.lane_width if ctx is not None else 0.0
        self.summary.put(LineReport(stamp=self.clock.now_ns(), source=self.name, fits=[
            LineFit(a=0.0, b=0.0, c=width, confidence=1.0, valid_length=float(self.seen))]))
