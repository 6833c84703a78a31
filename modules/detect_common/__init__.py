"""Helpers shared by the road detection modules of thesis sections 6 and 7.

The detection result type, the conversion to the bus `LineReport`, frame decoding, ground
mapping at a reduced image size, RANSAC line extraction with confidence, endpoint filtering,
confidence over time, the overlay drawing and the evaluation against ground truth.
"""
