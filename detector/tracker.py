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

import numba
import numpy as np

from mine_nav_common.options import build, enum_value, in_range

from . import _kernel as K
from .config import DetectorConfig
from .core import EdgeDetector, EdgeResult, SeedLike, _check_heading, _seed
from .openings import OPENING_FIELDS, OpeningsConfig, openings_kernel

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


_F = K.FEATURES
_LEFT_VALID, _RIGHT_VALID, _CENTRE, _LEFT, _RIGHT = (
    _F.left_valid, _F.right_valid, _F.centre_heading, _F.left_angle, _F.right_angle
)  # fmt: skip


@numba.njit(cache=True)
def _next_gate(features, heading, max_offset):
    """The tracked gate after a scan with these features: the road's direction relative to the
    sensor (the centre line's, or the one edge's), within ``max_offset`` (feature units)."""
    left, right = features[_LEFT_VALID] > 0, features[_RIGHT_VALID] > 0
    road = 0.0
    if left and right:
        road = features[_CENTRE]
    elif left:
        road = features[_LEFT]
    elif right:
        road = features[_RIGHT]
    road = max(-max_offset, min(max_offset, road))
    return heading + road * (0.5 * math.pi)


@numba.njit(cache=True)
def _track_kernel(
    ranges, cos_a, sin_a, gate, heading, prm, seed, lines, regions, labels, features, max_offset, openings_prm
):
    """One scan: the edges judged by ``gate``, their features, the next gate (the same when
    ``max_offset`` < 0: the sensor's gate) and, with ``openings_prm`` not empty, the openings."""
    nreg, _ = K.detect_kernel(ranges, cos_a, sin_a, gate, prm, seed, lines, regions, labels)
    K.features_kernel(lines, heading, prm[1], features)
    next_gate = gate if max_offset < 0.0 else _next_gate(features, heading, max_offset)
    if openings_prm.shape[0] == 0:
        return next_gate, np.empty((0, OPENING_FIELDS))
    return next_gate, openings_kernel(ranges, cos_a, sin_a, regions[:nreg], openings_prm, prm[0], prm[1], gate)


class EdgeTracker:
    """An ``EdgeDetector`` for a sequence of scans from one sensor. Call :meth:`reset` between sequences.

    ``heading`` is the sensor's forward direction in its scan frame, rad; features are always
    expressed relative to it, whatever the gate. ``openings`` configures :meth:`openings`.
    """

    def __init__(
        self,
        angles: np.ndarray,
        config: DetectorConfig | dict | None = None,
        tracking: TrackingConfig | dict | None = None,
        *,
        heading: float = 0.0,
        openings: OpeningsConfig | dict | None = None,
    ) -> None:
        self.detector = EdgeDetector(angles, config)
        self.tracking = build(TrackingConfig, tracking, "TrackingConfig")
        self.heading = _check_heading(heading)
        self.openings_config = build(OpeningsConfig, openings, "OpeningsConfig")
        # in feature units; -1: the gate stays on the sensor's heading
        tracked = self.tracking.gate is HeadingGate.TRACKED
        self._max_offset = math.radians(self.tracking.max_offset_deg) / _HALF_PI if tracked else -1.0
        self._features = np.empty(K.N_FEATURES)
        self._no_openings = np.empty(0)
        self.reset()

    def reset(self) -> None:
        """Forget the road: the next scan is gated on the sensor's heading."""
        self.gate = self.heading
        """The heading the next scan's lines must agree with, rad in the scan frame."""

    def features(self, ranges: np.ndarray, *, rng: SeedLike = None) -> np.ndarray:
        """The feature vector of ``EdgeResult.features`` relative to ``heading`` (float64 view of an
        internal buffer, overwritten by the next call); then moves the gate."""
        self._track(ranges, rng, self._no_openings)
        return self._features

    def openings(self, ranges: np.ndarray, *, rng: SeedLike = None) -> np.ndarray:
        """The scan's openings as ``opening_records`` gives them (``O_*`` records, nearest first),
        found with ``openings_config`` in one compiled pass with the edges; the features are then
        :attr:`last_features`. Then moves the gate. The same as ``opening_records(detect(...))``
        without building the result."""
        return self._track(ranges, rng, self.openings_config.as_array)

    def _track(self, ranges: np.ndarray, rng: SeedLike, openings_prm: np.ndarray) -> np.ndarray:
        d = self.detector
        self.gate, found = _track_kernel(
            d._checked(ranges), d._cos, d._sin, self.gate, self.heading, d.config.as_array, _seed(rng),
            d._lines, d._regions, d._labels, self._features, self._max_offset, openings_prm,
        )  # fmt: skip
        return found

    def detect(self, ranges: np.ndarray, *, rng: SeedLike = None) -> EdgeResult:
        """The full result for one scan; its ``heading`` is the gate the scan was judged by. Then moves the gate."""
        result = self.detector.detect(ranges, heading=self.gate, rng=rng)
        self._advance()
        return result

    @property
    def last_features(self) -> np.ndarray:
        """The feature vector of the last scan, as :meth:`features` returns it (also after :meth:`detect`)."""
        return self._features

    def _advance(self) -> None:
        K.features_kernel(self.detector.last_lines, self.heading, self.detector.config.range_max, self._features)
        if self._max_offset >= 0.0:
            self.gate = _next_gate(self._features, self.heading, self._max_offset)

    @property
    def last_lines(self) -> np.ndarray:
        """Line records (2, 15) of the last scan."""
        return self.detector.last_lines
