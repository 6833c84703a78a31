"""Edge Crawler (thesis section 7): road-shaped edges from curve extraction and filtering."""

from modules.edge_crawler.core import EdgeCrawler, EdgeCrawlerParams

__all__ = ["EdgeCrawler", "EdgeCrawlerParams"]
