"""The ``edges`` observation's layout, defined once: every reader indexes it by name.

``EDGE_LAYOUT`` is the detector's features (``detector.FEATURES``) followed by the loader's own
state and the route command. ``obs[EDGE_LAYOUT.left_distance]``, ``obs[EDGE_LAYOUT.command]``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from detector import FEATURES, EdgeTracker
from mine_nav_common.layout import Field, Layout

if TYPE_CHECKING:
    from .config import EnvConfig

EDGE_LAYOUT = FEATURES + Layout(
    [
        Field("speed", -1, 1, "front-axle speed / vehicle.max_speed"),
        Field("articulation", -1, 1, "articulation angle / vehicle.max_articulation"),
        Field("command", 0, 1, "next junction's command, one-hot [left, straight, right]", size=3),
    ]
)
"""The ``edges`` observation (float32); detector distances are over ``lidar.range_max``."""

DETECTOR_PART = slice(0, FEATURES.size)
"""Where the detector's features lie in the ``edges`` observation."""


def edge_tracker(config: EnvConfig) -> EdgeTracker:
    """The detector as the env runs it: the lidar's beams, the detector and tracking configs, the
    heading gate starting at the front body's heading in the sensor frame."""
    lidar = config.lidar
    return EdgeTracker(lidar.angles, config.detector, config.tracking, heading=-math.radians(lidar.mount_heading_deg))


__all__ = ["DETECTOR_PART", "EDGE_LAYOUT", "edge_tracker"]
