"""A classic PID roadway follower on the edge detector's features, as parts.

``PIDFollower`` (``follower``) composes the wall loop and speed law (``loop``), the junction plan
(``plan``), and the blind turn along a wall and the collision shield (``shield``), which read the
raw scan; its gains are one dataclass per concern (``gains``: ``PIDGains``), and ``PRESETS`` names
the followers of record: ``default`` (the parts all on, on the ``both`` observation), ``classic``
(``EDGES_ONLY``: the paper's kind, on the edges alone) and ``legacy`` (the first saved models').
"""

from .follower import MEMORY_LAYOUT, FollowMode, PIDFollower, require_rate_steering
from .gains import (
    EDGES_ONLY,
    FLAT_NAMES,
    GROUPS,
    LEGACY,
    PRESETS,
    BlindTurn,
    BlindTurnGains,
    LoopGains,
    Odometry,
    PIDGains,
    PlanGains,
    ShieldGains,
    SpeedGains,
)
from .loop import WallLoop, pursuit_steer
from .plan import JunctionPlan, Sighting, rounded_corner
from .shield import CONTOUR_CONE, SHIELD_RATES, Beams, CollisionShield, ContourSteering

__all__ = [
    "CONTOUR_CONE",
    "EDGES_ONLY",
    "FLAT_NAMES",
    "GROUPS",
    "LEGACY",
    "MEMORY_LAYOUT",
    "PRESETS",
    "SHIELD_RATES",
    "Beams",
    "BlindTurn",
    "BlindTurnGains",
    "CollisionShield",
    "ContourSteering",
    "FollowMode",
    "JunctionPlan",
    "LoopGains",
    "Odometry",
    "PIDFollower",
    "PIDGains",
    "PlanGains",
    "ShieldGains",
    "Sighting",
    "SpeedGains",
    "WallLoop",
    "pursuit_steer",
    "require_rate_steering",
    "rounded_corner",
]
