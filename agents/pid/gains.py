"""The PID follower's gains, one frozen dataclass per concern, and the named presets."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from mine_nav_common.options import build, enum_value, in_range, positive


class Odometry(StrEnum):
    """How the junction plan dead-reckons a step from the readings at its end (speed, articulation)."""

    STEP_MEAN = "step_mean"
    """With the mean of those readings and the previous step's (the trapezoid rule)."""
    STEP_END = "step_end"
    """With those readings alone (the follower of the models saved before ``STEP_MEAN``)."""


class BlindTurn(StrEnum):
    """How a junction turn is steered while no wall of the commanded branch has been taken."""

    CONTOUR = "contour"
    """Along the commanded side's wall on the raw scan, ``BlindTurnGains.clearance`` m from its
    nearest return at a probe ``BlindTurnGains.probe`` m ahead of the sensor, so the loader bends
    with the wall into whatever the branch turns out to be. Reads the raw scan: ``observation="both"``."""
    PLAN = "plan"
    """Pursue the dead-reckoned 90 deg plan (``PlanGains.turn_delay``). Reads the ``edges``
    observation alone (a residual policy's PID, DAgger's teacher, the follower of the models
    saved before ``CONTOUR``)."""


@dataclass(frozen=True)
class LoopGains:
    """The wall-following loop: a PID on a look-ahead lateral error sets the desired articulation,
    a proportional loop turns it into the articulation-rate action."""

    kp: float = 0.35
    """Desired articulation per metre of look-ahead lateral error, rad/m."""
    ki: float = 0.01
    """Integral gain, rad/(m s)."""
    kd: float = 0.0
    """Derivative gain, rad s/m."""
    derivative_tau: float = 0.3
    """Time constant of the derivative's low-pass filter, s."""
    integral_limit: float = 2.0
    """Anti-windup clamp of the error integral, m s."""
    look_ahead: float = 5.0
    """Look-ahead distance ahead of the sensor for the lateral error, m."""
    k_articulation: float = 8.0
    """Articulation-rate action per radian of articulation error (then clipped to +-1)."""
    max_articulation: float = 0.70
    """Limit on the desired articulation, rad (kept just inside the vehicle's own limit)."""
    clearance: float = 2.5
    """Wall distance kept in LEFT/RIGHT mode, m."""
    lone_wall_jump: float = 1.5
    """Following the centre with one wall in view: a wall farther than the half-width estimate
    plus this is not followed (the roadway widened on its side: a chamber, a junction's bell); the
    follower holds its heading along it, m. 0: always followed."""

    def __post_init__(self) -> None:
        positive(self, "kp", "derivative_tau", "integral_limit", "look_ahead", "k_articulation")
        positive(self, "max_articulation", "clearance")
        positive(self, "ki", "kd", "lone_wall_jump", allow_zero=True)


@dataclass(frozen=True)
class SpeedGains:
    """The speed law: cruise where the roadway is plain, slow where it is not."""

    cruise: float = 2.5
    """Speed with both edges in view and small heading error, m/s."""
    slow: float = 1.5
    """Speed when an edge is missing or the heading error is large, and through junctions, m/s."""
    slow_heading: float = 0.25
    """Heading error above which the follower slows down, rad."""
    slow_articulation: float = 0.15
    """Articulation above which the follower slows down (a curve), rad."""

    def __post_init__(self) -> None:
        positive(self, "cruise", "slow", "slow_heading", "slow_articulation")


@dataclass(frozen=True)
class PlanGains:
    """The junction plan: a virtual centre line through a junction, laid when the commanded side
    opens, refined by each sighting of the commanded branch and pursued by dead reckoning."""

    mouth_ahead: float = 1.0
    """The commanded side counts as open when its edge ends less than this far ahead, m."""
    turn_delay: float = 9.0
    """The planned turn's corner lies this far ahead of the sensor when the commanded side opens, m."""
    pursuit_distance: float = 5.0
    """Look-ahead of the pure pursuit through a junction, m."""
    branch_freeze: float = 4.0
    """With the commanded branch observed (v2), a junction plan follows each new sighting of it
    until the front axle comes this close to the corner (or the mouth ahead), m."""
    mouth_slack: float = 0.5
    """With the commanded branch observed (v2): the commanded side counts as open only when the
    observed mouth's near end also lies within ``mouth_ahead`` plus this of the sensor, m."""
    turn_shift: float = 0.65
    """With the branch's walls in view (v2): the corner moves along the drift by this fraction of
    the change of the route's arc tangent from a 90 deg turn's (earlier for shallower turns)."""
    line_lead: float = 3.0
    """With the branch's centre line placed from its wall in view (v2): when that line crosses the
    drift at least this far before the timed corner, the turn's corner moves there, m (a sharp
    mouth, as at a Y, opens later than a mined-out one)."""
    square_cone_deg: float = 10.0
    """For a branch within this angle of square to the drift, the corner moves to where the
    branch's centre line (placed from its wall in view) crosses the drift whenever that lies
    before the timed corner, not only ``line_lead`` m before it, deg: crosscuts with sharp or
    slashed corners open early (with ``turn_radius``). 0: only ``line_lead``."""
    turn_radius: float = 8.0
    """A turn whose corner moved to the branch's centre line is rounded by an arc of this radius
    (its tangents at most as long), m; 0: a sharp corner, cut by the pursuit."""
    wall_mouth_ratio: float = 3.0
    """With the branch's walls in view (v2), their direction is taken only while the mouth is at
    most this many times the design width wide: wider than any single branch's bell, such a
    mouth is a crosscut's slashed corners, whose chamfer the openings take for the branch's
    wall; the turn then keeps its square plan. 0: always taken."""
    exit_cone_deg: float = 25.0
    """Straight on, only an opening ahead within this angle of the heading, its axis too, is steered for, deg."""
    branch_weight: float = 0.3
    """The least weight of a new sighting in the plan's running average of the branch."""
    chamber_width: float = 1.5
    """Straight on, an opening ahead is steered for when the walls are this many design widths
    apart or not both in view (a stope's exit)."""
    handover_free: float = 1.5
    """A junction plan ends, past its corner, once both walls are in view, aligned with the
    heading and running on at least this far ahead of the sensor, m."""
    handover_past: float = 8.0
    """With both walls in view and aligned but no run ahead read on either side, a junction plan
    also ends once the front axle is this far along the branch past the corner, m; 0: never."""
    odometry: Odometry = Odometry.STEP_MEAN
    """How a junction plan dead-reckons the loader's pose."""

    def __post_init__(self) -> None:
        positive(self, "mouth_ahead", "turn_delay", allow_zero=True)
        positive(self, "pursuit_distance", "branch_freeze", "chamber_width")
        positive(self, "handover_free", "handover_past", allow_zero=True)
        positive(self, "mouth_slack", "turn_shift", "line_lead", "turn_radius", "wall_mouth_ratio", allow_zero=True)
        in_range(self, "square_cone_deg", 0.0, 90.0)
        in_range(self, "exit_cone_deg", 1.0, 90.0)
        in_range(self, "branch_weight", 0.0, 1.0)
        object.__setattr__(self, "odometry", enum_value(Odometry, self.odometry, "PlanGains.odometry"))


@dataclass(frozen=True)
class BlindTurnGains:
    """How a junction turn is steered until a wall of the commanded branch is taken."""

    mode: BlindTurn = BlindTurn.CONTOUR
    """'contour' (along the commanded side's wall on the raw scan) or 'plan' (the 90 deg plan);
    a slashed crosscut's chamfer (``PlanGains.wall_mouth_ratio``) keeps the square plan."""
    clearance: float = 3.0
    """``BlindTurn.CONTOUR``: distance kept between the probe and the commanded side's nearest return, m."""
    probe: float = 3.0
    """``BlindTurn.CONTOUR``: the probe lies this far ahead of the sensor along the front body, m."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", enum_value(BlindTurn, self.mode, "BlindTurnGains.mode"))
        positive(self, "clearance", "probe")


@dataclass(frozen=True)
class ShieldGains:
    """The collision shield: both bodies rolled out under the chosen steering, on the raw scan."""

    margin: float = 0.35
    """The steering taken is the one nearest the follower's (of nine rates from -1 to 1) whose
    rollout over ``horizon`` keeps both bodies this far from every return, m; 0: no shield (the
    follower of the edges alone)."""
    horizon: float = 2.0
    """The rollout: this long at the current speed (or half the commanded, if faster) and a steady
    articulation rate, s."""

    def __post_init__(self) -> None:
        positive(self, "margin", allow_zero=True)
        positive(self, "horizon")


GROUPS: dict[str, type] = {
    "loop": LoopGains,
    "speed": SpeedGains,
    "plan": PlanGains,
    "blind": BlindTurnGains,
    "shield": ShieldGains,
}
"""``PIDGains``' concerns and their dataclasses."""

FLAT_NAMES: dict[str, tuple[str, str]] = {
    **{f.name: ("loop", f.name) for f in dataclasses.fields(LoopGains)},
    "cruise_speed": ("speed", "cruise"),
    "slow_speed": ("speed", "slow"),
    "slow_heading": ("speed", "slow_heading"),
    "slow_articulation": ("speed", "slow_articulation"),
    **{f.name: ("plan", f.name) for f in dataclasses.fields(PlanGains)},
    "blind_turn": ("blind", "mode"),
    "contour_clearance": ("blind", "clearance"),
    "contour_probe": ("blind", "probe"),
    "shield_margin": ("shield", "margin"),
    "shield_horizon": ("shield", "horizon"),
}
"""Each gain's name in the flat ``PIDGains`` of before, and where it lives now (concern, field):
how ``PIDGains.from_saved`` reads the gains saved with older models and ``PIDGains.replace``
takes a gain by its name alone."""


@dataclass(frozen=True)
class PIDGains:
    """The follower's gains by concern (tuned by ``python -m agents.tune_pid``); each concern a
    dataclass or a mapping of its fields. ``PRESETS`` names the followers of record."""

    loop: LoopGains = field(default_factory=LoopGains)
    speed: SpeedGains = field(default_factory=SpeedGains)
    plan: PlanGains = field(default_factory=PlanGains)
    blind: BlindTurnGains = field(default_factory=BlindTurnGains)
    shield: ShieldGains = field(default_factory=ShieldGains)

    def __post_init__(self) -> None:
        for name, cls in GROUPS.items():
            object.__setattr__(self, name, build(cls, getattr(self, name), f"PIDGains.{name}"))

    @property
    def reads_scan(self) -> bool:
        """Does a follower with these gains need the raw scan (``CONTOUR`` or the shield)?"""
        return self.blind.mode is BlindTurn.CONTOUR or self.shield.margin > 0.0

    def replace(self, **changes: Any) -> PIDGains:
        """These gains with ``changes``: concerns (dataclasses, or mappings of the fields to change)
        or single gains by their flat name (``FLAT_NAMES``: ``turn_delay=8.0``, ``shield_margin=0``)."""
        groups = {name: dataclasses.asdict(getattr(self, name)) for name in GROUPS}
        for key, value in changes.items():
            if key in GROUPS:
                given = dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value
                if not isinstance(given, Mapping):
                    raise TypeError(f"PIDGains.{key}: expected a mapping or {GROUPS[key].__name__}, got {value!r}")
                groups[key].update(given)
            elif key in FLAT_NAMES:
                group, name = FLAT_NAMES[key]
                groups[group][name] = value
            else:
                raise ValueError(
                    f"PIDGains: unknown gain {key!r}; valid: the concerns {list(GROUPS)} or the gains {list(FLAT_NAMES)}"
                )
        return PIDGains(**groups)

    def flat(self) -> dict[str, Any]:
        """Every gain by its flat name (``FLAT_NAMES``)."""
        return {key: getattr(getattr(self, group), name) for key, (group, name) in FLAT_NAMES.items()}

    @classmethod
    def from_saved(cls, saved: Mapping[str, Any]) -> PIDGains:
        """Gains saved with a model: by concern, or flat as models saved them before the concerns
        (the gains it predates keep their values of then, ``LEGACY``)."""
        if saved and set(saved) <= set(GROUPS):
            return build(cls, saved, "saved PID gains")
        return LEGACY.replace(**saved)


EDGES_ONLY = PIDGains(blind={"mode": BlindTurn.PLAN}, shield={"margin": 0.0})
"""The classic follower of the paper's kind, on the ``edges`` observation alone: its junction
turns without a branch wall in view are the dead-reckoned plan, and it has no shield (a residual
policy's PID, DAgger's teacher; ``pid-classic`` in ``agents.evaluate``)."""

LEGACY = PIDGains(
    loop={"lone_wall_jump": 0.0},
    plan={
        "handover_free": 2.0,
        "handover_past": 0.0,
        "odometry": Odometry.STEP_END,
        "square_cone_deg": 0.0,
        "turn_radius": 0.0,
        "wall_mouth_ratio": 0.0,
    },
    blind={"mode": BlindTurn.PLAN},
    shield={"margin": 0.0},
)
"""The follower of the first models saved with their gains: the gains added since at the values
that reproduce it (``PIDGains.from_saved`` fills what a saved model predates from these)."""

PRESETS: dict[str, PIDGains] = {"default": PIDGains(), "classic": EDGES_ONLY, "legacy": LEGACY}
"""The followers of record by name."""
