"""The EdgeCrawler node: one camera's frames in, its LineReport out (see detect_common.node)."""

from __future__ import annotations

from pydantic import Field

from modules.detect_common.node import CameraDetectorNode, CameraNodeParams
from modules.edge_crawler.core import EdgeCrawler, EdgeCrawlerParams


class Params(CameraNodeParams):
    detector: EdgeCrawlerParams = Field(default_factory=EdgeCrawlerParams)


class EdgeCrawlerNode(CameraDetectorNode):
    Params = Params

    @classmethod
    def make_core(cls, params: Params) -> EdgeCrawler:
        return EdgeCrawler(params.detector)
