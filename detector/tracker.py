"""Scan-to-scan edge detection: the heading gate follows the roadway found in the previous scan.

The detector keeps a region's line only within ``heading_tolerance_deg`` of a heading. Bi, Duan
& Ren take the vehicle's. In a tight curve the roadway beside the sensor turns away from the
vehicle's heading by more than that (about 30 deg at 4 m ahead of the joint in a 9 m radius
turn), so a gate fixed to the sensor rejects the walls beside the vehicle and keeps only what
still points the vehicle's way, such as the straight behind the curve. ``EdgeTracker`` centres
the gate on the road heading of the previous scan instead, within ``max_offset_deg`` of the
sensor's heading, and returns to the sensor's heading whenever a scan shows no edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from mine_nav_common.options import build, enum_value, in_range

from . import _kernel as K
from .config import DetectorConfig
from .core import EdgeDetector, EdgeResult, SeedLike, _check_heading

_HALF_PI = 0.5 * math.pi


class HeadingGate(StrEnum):
    """Which heading a scan's lines must agree with."""

    SENSOR = "sensor"
    """The sensor's own heading, every scan (the paper's rule)."""
    TRACKED = "tracked"
    """The road heading found in the previous scan (the sensor's after a scan with no edge)."""


@dataclass(frozen=True)
class TrackingConfig:
    """How the heading gate moves from scan to scan."""

    gate: HeadingGate = HeadingGate.TRACKED
    """'sensor' or 'tracked'."""
    max_offset_deg: float = 35.0
    """The tracked gate stays within this angle of the sensor's heading, deg (0-80)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "gate", enum_value(HeadingGate, self.gate, "TrackingConfig.gate"))
        in_range(self, "max_offset_deg", 0.0, 80.0)


class EdgeTracker:
    """An ``EdgeDetector`` for a sequence of scans from one sensor. Call :meth:`reset` between sequences.

    ``heading`` is the sensor's forward direction in its scan frame, rad; features are always
    expressed relative to it, whatever the gate.
    """

    def __init__(
        self,
        angles: np.ndarray,
        config: DetectorConfig | dict | None = None,
        tracking: TrackingConfig | dict | None = None,
        *,
        heading: float = 0.0,
    ) -> None:
        self.detector = EdgeDetector(angles, config)
        self.tracking = build(TrackingConfig, tracking, "TrackingConfig")
        self.heading = _check_heading(heading)
        self._max_offset = math.radians(self.tracking.max_offset_deg) / _HALF_PI  # in feature units
        self._features = np.empty(K.N_FEATURES)
        self.reset()

    def reset(self) -> None:
        """Forget the road: the next scan is gated on the sensor's heading."""
        self.gate = self.heading
        """The heading the next scan's lines must agree with, rad in the scan frame."""

    def features(self, ranges: np.ndarray, *, rng: SeedLike = None) -> np.ndarray:
        """The feature vector of ``EdgeResult.features`` relative to ``heading`` (float64 view of an
        internal buffer, overwritten by the next call); then moves the gate."""
        self.detector._run(ranges, self.gate, rng)
        return self._advance()

    def detect(self, ranges: np.ndarray, *, rng: SeedLike = None) -> EdgeResult:
        """The full result for one scan; its ``heading`` is the gate the scan was judged by. Then moves the gate."""
        result = self.detector.detect(ranges, heading=self.gate, rng=rng)
        self._advance()
        return result

    @property
    def last_features(self) -> np.ndarray:
        """The feature vector of the last scan, as :meth:`features` returns it (also after :meth:`detect`)."""
        return self._features

    def _advance(self) -> np.ndarray:
        out = self._features
        K.features_kernel(self.detector.last_lines, self.heading, self.detector.config.range_max, out)
        if self.tracking.gate is HeadingGate.TRACKED:
            # the road's direction relative to the sensor: the centre line's, or the one edge's
            F = K.FEATURES
            left, right = out[F.left_valid] > 0, out[F.right_valid] > 0
            road = (
                out[F.centre_heading]
                if left and right
                else out[F.left_angle]
                if left
                else out[F.right_angle]
                if right
                else 0.0
            )
            road = max(-self._max_offset, min(self._max_offset, road))
            self.gate = self.heading + road * _HALF_PI
        return out

    @property
    def last_lines(self) -> np.ndarray:
        """Line records (2, 15) of the last scan."""
        return self.detector.last_lines
