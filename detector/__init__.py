"""RANSAC roadway-edge detector for 2-D lidar scans (Bi, Duan & Ren 2020).

Works on plain arrays in the sensor frame and knows nothing of any simulator::

    from detector import detect
    result = detect(ranges, angles, heading=0.0)
    result.left, result.right, result.metrics, result.features()

For a sequence of scans from one sensor, ``EdgeTracker`` lets the heading gate follow the
roadway found in the previous scan (tight curves keep the wall beside the vehicle), and
``OpeningTracker`` keeps the openings ``find_openings`` saw in earlier scans, moved by odometry.
"""

from ._kernel import FEATURES
from .config import DetectorConfig
from .core import (
    BatchResult,
    EdgeDetector,
    EdgeResult,
    Metrics,
    Region,
    WallLine,
    detect,
    detect_batch,
    detect_scan,
)
from .opening_tracker import OpeningTracker, OpeningTrackingConfig
from .openings import Opening, OpeningsConfig, Side, find_openings
from .tracker import EdgeTracker, HeadingGate, TrackingConfig

__all__ = [
    "FEATURES",
    "BatchResult",
    "DetectorConfig",
    "EdgeDetector",
    "EdgeResult",
    "EdgeTracker",
    "HeadingGate",
    "Metrics",
    "Opening",
    "OpeningTracker",
    "OpeningTrackingConfig",
    "OpeningsConfig",
    "Region",
    "Side",
    "TrackingConfig",
    "WallLine",
    "detect",
    "detect_batch",
    "detect_scan",
    "find_openings",
]
