"""The ``edges`` observation's layout, defined once: every reader indexes it by name.

``EDGE_LAYOUT`` is the detector's features (``detector.FEATURES``) followed by the loader's own
state and the route command. ``obs[EDGE_LAYOUT.left_distance]``, ``obs[EDGE_LAYOUT.command]``.
Since ``MineNav-v2`` the commanded branch follows (``BRANCH_LAYOUT``): the whole observation is
laid out as ``EDGE_BRANCH_LAYOUT``, whose first fields are ``EDGE_LAYOUT``'s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from detector import FEATURES, EdgeTracker, Opening, Side
from mine_nav_common.angles import wrap_angle
from mine_nav_common.layout import Field, Layout

if TYPE_CHECKING:
    from .config import EnvConfig

STATE_LAYOUT = Layout(
    [
        Field("speed", -1, 1, "front-axle speed / vehicle.max_speed"),
        Field("articulation", -1, 1, "articulation angle / vehicle.max_articulation"),
        Field("command", 0, 1, "next junction's command, one-hot [left, straight, right]", size=3),
    ]
)
"""The loader's own state and the route command: the end of the ``edges`` observation's first part,
and of the ``scan`` observation with ``scan_state``."""

EDGE_LAYOUT = FEATURES + STATE_LAYOUT
"""The ``edges`` observation (float32) of ``MineNav-v0`` and ``-v1``; detector distances are over ``lidar.range_max``."""

BRANCH_LAYOUT = Layout(
    [
        Field("branch_valid", 0, 1, "1: an opening on the commanded side in view (straight: one ahead)"),
        Field("branch_bearing", -1, 1, "bearing of its mouth's centre / pi"),
        Field("branch_range", 0, 1, "range of its mouth's centre / s"),
        Field("branch_axis", -1, 1, "direction of the branch beyond the mouth / pi"),
        Field("branch_width", 0, 1, "the mouth's width along its wall / s"),
        Field("branch_axis_walls", 0, 1, "1: the axis is the branch's walls'; 0: the mouth's normal"),
        Field("branch_line_bearing", -1, 1, "bearing of where the branch's centre line crosses the mouth / pi"),
        Field("branch_line_range", 0, 1, "range of that point / s (both the mouth's centre's when axis_walls is 0)"),
    ]
)
"""The commanded branch (``detector.find_openings``), relative to the sensor's heading."""

EDGE_BRANCH_LAYOUT = EDGE_LAYOUT + BRANCH_LAYOUT
"""The ``edges`` observation since ``MineNav-v2``: ``EDGE_LAYOUT``, then ``BRANCH_LAYOUT``."""

DETECTOR_PART = slice(0, FEATURES.size)
"""Where the detector's features lie in the ``edges`` observation."""

STATE_PART = slice(FEATURES.size, EDGE_LAYOUT.size)
"""Where ``STATE_LAYOUT`` lies in the ``edges`` observation."""

BRANCH_PART = slice(EDGE_LAYOUT.size, EDGE_BRANCH_LAYOUT.size)
"""Where the commanded branch lies in a v2 ``edges`` observation."""

COMMAND_SIDES = (Side.LEFT, Side.AHEAD, Side.RIGHT)
"""The opening each route command (0 left, 1 straight, 2 right) asks for."""


def edge_layout(config: EnvConfig) -> Layout:
    """The ``edges`` observation's layout under ``config``."""
    return EDGE_BRANCH_LAYOUT if config.branch else EDGE_LAYOUT


def edge_tracker(config: EnvConfig) -> EdgeTracker:
    """The detector as the env runs it: the lidar's beams, the detector and tracking configs, the
    heading gate starting at the front body's heading in the sensor frame."""
    lidar = config.lidar
    return EdgeTracker(lidar.angles, config.detector, config.tracking, heading=-math.radians(lidar.mount_heading_deg))


def commanded_opening(openings: Sequence[Opening], command: int) -> Opening | None:
    """The nearest opening on the side the route command asks for (``COMMAND_SIDES``), or None."""
    side = COMMAND_SIDES[command]
    return next((o for o in openings if o.side is side), None)


def branch_axis(opening: Opening) -> tuple[float, bool]:
    """(direction, from the branch's walls) of the branch beyond ``opening``: its walls' axis when
    they are in view, else the mouth's normal pointing away from the sensor, rad in its frame.

    The normal stands in for the detector's free-space axis, which points along the beams through
    the mouth rather than along an oblique branch.
    """
    if opening.axis_from_walls:
        return opening.axis, True
    (x0, y0), (x1, y1) = opening.start, opening.end
    nx, ny = y0 - y1, x1 - x0
    cx, cy = opening.centre
    if nx * cx + ny * cy < 0.0:
        nx, ny = -nx, -ny
    return math.atan2(ny, nx), False


def branch_features(opening: Opening | None, heading: float, range_scale: float, out: np.ndarray) -> None:
    """Write ``BRANCH_LAYOUT``'s values for ``opening`` (None: not in view, all zeros) into ``out``.

    ``heading``: the sensor's forward direction in the scan frame, rad; angles are relative to it.
    """
    if opening is None:
        out[:] = 0.0
        return
    axis, walls = branch_axis(opening)
    out[0] = 1.0
    out[1] = wrap_angle(opening.bearing - heading) / math.pi
    out[2] = min(opening.range / range_scale, 1.0)
    out[3] = wrap_angle(axis - heading) / math.pi
    out[4] = min(opening.width / range_scale, 1.0)
    out[5] = 1.0 if walls else 0.0
    x, y = opening.axis_crossing
    out[6] = wrap_angle(math.atan2(y, x) - heading) / math.pi
    out[7] = min(math.hypot(x, y) / range_scale, 1.0)


__all__ = [
    "BRANCH_LAYOUT",
    "BRANCH_PART",
    "COMMAND_SIDES",
    "DETECTOR_PART",
    "EDGE_BRANCH_LAYOUT",
    "EDGE_LAYOUT",
    "STATE_LAYOUT",
    "STATE_PART",
    "branch_axis",
    "branch_features",
    "commanded_opening",
    "edge_layout",
    "edge_tracker",
]
