"""A classic PID roadway follower on the edge detector's features, and a ground-truth oracle.

The follower reads the ``edges`` observation of ``MineNav`` (layout in the env's docstring):
wall distances and angles per side, own speed and articulation, the route command and, since
``MineNav-v2``, the commanded branch; given the ``both`` observation, also the raw scan, for
junction turns made blind (below). A PID on a look-ahead lateral error sets the
desired articulation angle; a proportional loop turns that into the articulation-rate action. At
a junction whose command is left or right, the follower holds the wall on that side. When that
wall opens into the mouth, it lays a virtual centre line turning into the branch and pursues it,
tracking its own front-axle pose by dead reckoning (speed and articulation through the
articulated kinematics), until both walls of the branch are seen aligned ahead.

On a v1 observation the turn is 90 deg, its corner ``turn_delay`` m past the opening. On a v2
observation the branch in view sets it: the side counts as open only once the observed mouth
begins there (a wall lost early no longer starts the turn), the branch's walls give the turn's
direction and move its corner with the angle, and a sharp mouth's centre line moves the corner
back to where the branch leaves (at a square crosscut wherever it lies before the corner, the
turn then rounded).
Straight on, where the walls stand wider than the drift (a stope) or out of view, it aims along
the axis of the opening ahead.

Until a wall of the commanded branch is taken, the plan is blind: its 90 deg corner is a guess.
With the raw scan (``BlindTurn.CONTOUR``, the default on a ``both`` env) the follower then steers
along the commanded side's wall itself, holding a probe ahead of the sensor a fixed distance from
that wall's nearest return, so it bends with the wall into a branch whose walls it cannot yet
see (a cut-back Y); once a branch wall is taken it pursues the plan. A slashed crosscut's chamfer
(``wall_mouth_ratio``) keeps the square plan. With the raw scan, last, a shield
(``shield_margin``) rolls both bodies out for ``shield_horizon`` s under the chosen steering and,
if they would come too near a return, takes the nearest steering that keeps clear.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, NamedTuple

import numpy as np

from mine_nav_common.angles import wrap_angle
from mine_nav_common.layout import Field, Layout
from mine_nav_common.options import build, enum_value, in_range, positive
from mine_nav_env import EDGE_BRANCH_LAYOUT as E

HALF_PI = 0.5 * math.pi
CONTOUR_CONE = math.radians(5.0)
"""``BlindTurn.CONTOUR`` reads the returns more than this off dead ahead and astern, rad."""
SHIELD_RATES = np.linspace(-1.0, 1.0, 9)
"""The articulation-rate actions the shield chooses among."""
MEMORY_LAYOUT = Layout(
    [
        Field("plan", 0, 1, "1 while pursuing a planned junction turn"),
        Field("plan_x", -np.inf, np.inf, "front axle from the planned corner, plan frame / 10 m (during a plan)"),
        Field("plan_y", -np.inf, np.inf, "the same across / 10 m"),
        Field("plan_heading", -np.inf, np.inf, "front-axle heading in the plan frame, rad"),
        Field("half_width", 0, np.inf, "half-width estimate / 5 m"),
    ]
)
"""``PIDFollower.memory()``."""


class Sighting(NamedTuple):
    """The commanded branch of a v2 observation, in the follower's plan frame (m, rad)."""

    mouth: np.ndarray
    """The mouth's centre."""
    width: float
    """The mouth's width along its wall."""
    axis: float
    """The branch's direction."""
    walls: bool
    """The direction is the branch's walls' (else the mouth's normal)."""
    line: np.ndarray
    """Where the branch's centre line crosses the mouth (the mouth's centre without walls in view)."""


class Odometry(StrEnum):
    """How the follower dead-reckons a step from the readings at its end (speed, articulation)."""

    STEP_MEAN = "step_mean"
    """With the mean of those readings and the previous step's (the trapezoid rule)."""
    STEP_END = "step_end"
    """With those readings alone (the follower of the models saved before ``STEP_MEAN``)."""


class BlindTurn(StrEnum):
    """How a junction turn is steered while no wall of the commanded branch has been taken."""

    CONTOUR = "contour"
    """Along the commanded side's wall on the raw scan, ``contour_clearance`` m from its nearest
    return at a probe ``contour_probe`` m ahead of the sensor, so the loader bends with the wall
    into whatever the branch turns out to be. Reads the raw scan: ``observation="both"``."""
    PLAN = "plan"
    """Pursue the dead-reckoned 90 deg plan (``turn_delay``). Reads the ``edges`` observation alone
    (a residual policy's PID, DAgger's teacher, the follower of the models saved before ``CONTOUR``)."""


class FollowMode(StrEnum):
    """What the follower tracks."""

    CENTRE = "centre"
    LEFT = "left"
    RIGHT = "right"


@dataclass(frozen=True)
class PIDGains:
    """Gains and limits of the follower (tuned by ``python -m agents.tune_pid``)."""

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
    cruise_speed: float = 2.5
    """Speed with both edges in view and small heading error, m/s."""
    slow_speed: float = 1.5
    """Speed when an edge is missing or the heading error is large, m/s."""
    slow_heading: float = 0.25
    """Heading error above which the follower slows down, rad."""
    slow_articulation: float = 0.15
    """Articulation above which the follower slows down (a curve), rad."""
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
    most this many times ``default_width`` wide: wider than any single branch's bell, such a
    mouth is a crosscut's slashed corners, whose chamfer the openings take for the branch's
    wall; the turn then keeps its square plan. 0: always taken."""
    exit_cone_deg: float = 25.0
    """Straight on, only an opening ahead within this angle of the heading, its axis too, is steered for, deg."""
    branch_weight: float = 0.3
    """The least weight of a new sighting in the plan's running average of the branch."""
    chamber_width: float = 1.5
    """Straight on, an opening ahead is steered for when the walls are this many design widths
    apart or not both in view (a stope's exit), times ``default_width``."""
    lone_wall_jump: float = 1.5
    """Following the centre with one wall in view: a wall farther than the half-width estimate
    plus this is not followed (the roadway widened on its side: a chamber, a junction's bell); the
    follower holds its heading along it, m. 0: always followed."""
    handover_free: float = 1.5
    """A junction plan ends, past its corner, once both walls are in view, aligned with the
    heading and running on at least this far ahead of the sensor, m."""
    handover_past: float = 8.0
    """With both walls in view and aligned but no run ahead read on either side, a junction plan
    also ends once the front axle is this far along the branch past the corner, m; 0: never."""
    odometry: Odometry = Odometry.STEP_MEAN
    """How a junction plan dead-reckons the loader's pose."""
    blind_turn: BlindTurn = BlindTurn.CONTOUR
    """How a junction turn is steered until a wall of the commanded branch is taken (and unless its
    mouth is a slashed crosscut's, ``wall_mouth_ratio``, whose square plan serves)."""
    contour_clearance: float = 3.0
    """``BlindTurn.CONTOUR``: distance kept between the probe and the commanded side's nearest return, m."""
    contour_probe: float = 3.0
    """``BlindTurn.CONTOUR``: the probe lies this far ahead of the sensor along the front body, m."""
    shield_margin: float = 0.35
    """Reading the raw scan: the steering taken is the one nearest the follower's (of nine rates
    from -1 to 1) whose rollout over ``shield_horizon`` keeps both bodies this far from every
    return, m; 0: no shield (the follower of the edges alone)."""
    shield_horizon: float = 2.0
    """The shield's rollout: this long at the current speed (or half the commanded, if faster) and
    a steady articulation rate, s."""

    def __post_init__(self) -> None:
        positive(self, "kp", "derivative_tau", "integral_limit", "look_ahead", "k_articulation")
        positive(
            self, "max_articulation", "clearance", "cruise_speed", "slow_speed", "slow_heading", "slow_articulation"
        )
        positive(self, "ki", "kd", "mouth_ahead", "turn_delay", allow_zero=True)
        positive(self, "pursuit_distance", "branch_freeze", "chamber_width")
        positive(self, "lone_wall_jump", "handover_free", "handover_past", allow_zero=True)
        positive(self, "turn_shift", "line_lead", "turn_radius", "wall_mouth_ratio", allow_zero=True)
        positive(self, "contour_clearance", "contour_probe", "shield_horizon")
        positive(self, "shield_margin", allow_zero=True)
        in_range(self, "square_cone_deg", 0.0, 90.0)
        in_range(self, "exit_cone_deg", 1.0, 90.0)
        in_range(self, "branch_weight", 0.0, 1.0)
        object.__setattr__(self, "odometry", enum_value(Odometry, self.odometry, "PIDGains.odometry"))
        object.__setattr__(self, "blind_turn", enum_value(BlindTurn, self.blind_turn, "PIDGains.blind_turn"))

    @property
    def reads_scan(self) -> bool:
        """Does a follower with these gains need the raw scan (``CONTOUR`` or the shield)?"""
        return self.blind_turn is BlindTurn.CONTOUR or self.shield_margin > 0.0

    @classmethod
    def from_saved(cls, saved: dict[str, Any]) -> PIDGains:
        """Gains saved with a model; the fields it predates keep their values of then (``GAINS_BEFORE``)."""
        return build(cls, {**GAINS_BEFORE, **saved}, "saved PID gains")


EDGES_ONLY = PIDGains(blind_turn=BlindTurn.PLAN, shield_margin=0.0)
"""The default gains of a follower that reads the ``edges`` observation alone (a residual policy's
PID, DAgger's teacher)."""

GAINS_BEFORE: dict[str, Any] = {
    "blind_turn": BlindTurn.PLAN,
    "shield_margin": 0.0,
    "lone_wall_jump": 0.0,
    "handover_free": 2.0,
    "handover_past": 0.0,
    "odometry": Odometry.STEP_END,
    "square_cone_deg": 0.0,
    "turn_radius": 0.0,
    "wall_mouth_ratio": 0.0,
}
"""``PIDGains`` fields added after models were first saved with their gains, at the values that
reproduce the follower of those models (``PIDGains.from_saved``)."""


def articulation_for_curvature(curvature: float, l1: float, l2: float) -> float:
    """The articulation angle whose steady front-axle circle has this curvature (1/m).

    Solves curvature * (L1 cos g + L2) = sin g, i.e. sin(g - phi) = curvature * L2 / r with
    tan phi = curvature * L1 and r = hypot(1, curvature * L1).
    """
    r = math.hypot(1.0, curvature * l1)
    return math.atan2(curvature * l1, 1.0) + math.asin(max(-1.0, min(1.0, curvature * l2 / r)))


def pursuit_steer(
    axle: tuple[float, float, float],
    target: tuple[float, float],
    articulation: float,
    l1: float,
    l2: float,
    gains: PIDGains,
) -> float:
    """Pure pursuit from the front axle (x, y, heading) to a target point: the articulation-rate action."""
    x, y, th = axle
    c, s = math.cos(th), math.sin(th)
    dx, dy = target[0] - x, target[1] - y
    fx, fy = c * dx + s * dy, -s * dx + c * dy
    curvature = 2.0 * fy / max(fx * fx + fy * fy, 1e-6)
    goal = max(-gains.max_articulation, min(gains.max_articulation, articulation_for_curvature(curvature, l1, l2)))
    return max(-1.0, min(1.0, gains.k_articulation * (goal - articulation)))


def _require_rate_steering(cfg: Any, who: str) -> None:
    """``who`` commands articulation rates: an env with ``steering='angle'`` raises."""
    if cfg.steering != "rate":
        raise ValueError(f"{who} commands articulation rates: needs steering='rate', got {cfg.steering!r}")


class PIDFollower:
    """Reactive wall/centre follower. Call :meth:`reset` per episode, :meth:`act` per step.

    ``beam_angles`` (rad, the scan's beams in order) let it read the raw scan of a ``both``
    observation, which its default ``BlindTurn.CONTOUR`` needs; without them its defaults are
    ``EDGES_ONLY``, the follower of the ``edges`` observation alone.
    """

    def __init__(
        self,
        gains: PIDGains | None = None,
        mode: FollowMode | str = FollowMode.CENTRE,
        *,
        range_scale: float = 20.0,
        max_speed: float = 4.0,
        max_articulation: float = math.radians(42.0),
        dt: float = 0.1,
        default_width: float = 5.0,
        axles: tuple[float, float] = (1.8, 1.9),
        sensor_ahead: float = 4.0,
        beam_angles: np.ndarray | None = None,
        body: tuple[float, float, float] = (4.6, 5.9, 2.7),
        max_articulation_rate: float = math.radians(15.0),
    ) -> None:
        if gains is not None and gains.reads_scan and beam_angles is None:
            raise ValueError("PIDGains.blind_turn='contour' and shield_margin > 0 read the raw scan: give beam_angles")
        self.gains = gains or (PIDGains() if beam_angles is not None else EDGES_ONLY)
        self.mode = enum_value(FollowMode, mode, "mode")
        self.range_scale, self.max_speed, self.dt = range_scale, max_speed, dt
        self.max_articulation = max_articulation
        self.l1, self.l2 = axles
        self.default_width = default_width
        self.sensor_ahead = sensor_ahead
        self.body, self.max_articulation_rate = body, max_articulation_rate
        self._beams: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        if beam_angles is not None:
            a = np.asarray(beam_angles, dtype=np.float64)
            self._beams = (a, np.cos(a), np.sin(a))
        self.reset()

    @classmethod
    def for_env(
        cls, env: Any, gains: PIDGains | None = None, mode: FollowMode | str = FollowMode.CENTRE
    ) -> PIDFollower:
        """A follower scaled to an env's public config (range_max, top speed, control period)."""
        return cls.for_config(env.unwrapped.config, gains, mode)

    @classmethod
    def for_config(
        cls, cfg: Any, gains: PIDGains | None = None, mode: FollowMode | str = FollowMode.CENTRE
    ) -> PIDFollower:
        """A follower scaled to a ``mine_nav_env.EnvConfig``; it commands articulation rates.

        ``BlindTurn.CONTOUR`` reads the raw scan, which an env gives with ``observation="both"`` at
        the lidar's full resolution (no ``scan_beams``). Without ``gains``, the follower takes the
        defaults on such an env and ``EDGES_ONLY`` on any other; gains with ``CONTOUR`` on another
        raise.
        """
        _require_rate_steering(cfg, "the PID follower")
        reads_scan = cfg.observation.value == "both" and cfg.scan_beams is None
        if gains is not None and gains.reads_scan and not reads_scan:
            raise ValueError(
                "PIDGains.blind_turn='contour' and shield_margin > 0 read the raw scan: need an env with "
                f"observation='both' and scan_beams=None, got observation={cfg.observation.value!r}, "
                f"scan_beams={cfg.scan_beams!r} (or use blind_turn='plan', shield_margin=0: EDGES_ONLY)"
            )
        return cls(
            gains,
            mode,
            range_scale=cfg.lidar.range_max,
            max_speed=cfg.vehicle.max_speed,
            max_articulation=cfg.vehicle.max_articulation,
            dt=cfg.physics.dt,
            default_width=cfg.roadway.design_width,
            axles=(cfg.vehicle.front_axle_to_joint, cfg.vehicle.rear_axle_to_joint),
            sensor_ahead=cfg.lidar.mount_x,
            beam_angles=cfg.lidar.angles if reads_scan else None,
            body=(cfg.vehicle.front_overhang, cfg.vehicle.rear_overhang, cfg.vehicle.width),
            max_articulation_rate=math.radians(cfg.vehicle.max_articulation_rate_deg),
        )

    def reset(self) -> None:
        self.reset_loop()
        self.half_width = self.default_width / 2.0
        self.plan: np.ndarray | None = None  # virtual centre line through a junction, plan frame
        self.pose = np.zeros(3)  # front-axle pose (x, y, heading) in the plan frame
        self.last_articulation: float | None = None
        self.last_speed = 0.0
        self._rearm = False
        self._side = 0.0  # the planned turn's side: 1 left, -1 right
        self._chamfer = False  # the plan's mouth was too wide to take its branch wall (wall_mouth_ratio)

    def memory(self) -> np.ndarray:
        """The follower's memory (float32, laid out as ``MEMORY_LAYOUT``), after :meth:`act`.

        A junction manoeuvre's flag (1 while pursuing a planned turn), then, during one, the
        front axle's dead-reckoned position relative to the planned corner (/10 m) and heading
        in the plan frame (rad); last the half-width estimate (/5 m). A residual policy reads
        these, since what the PID will do next depends on them, not only on the observation.
        """
        hw = self.half_width / 5.0
        if self.plan is None:
            return np.array([0.0, 0.0, 0.0, 0.0, hw], dtype=np.float32)
        x, y, th = self.pose
        cx, cy = self._corner
        return np.array([1.0, (x - cx) / 10.0, (y - cy) / 10.0, th, hw], dtype=np.float32)

    def reset_loop(self) -> None:
        """Clear the PID's integral and derivative memory."""
        self.integral = 0.0
        self.derivative = 0.0
        self.last_error: float | None = None

    def _pid(self, error: float, articulation: float, heading_error: float, edges_seen: bool) -> tuple[float, float]:
        g, dt = self.gains, self.dt
        if self.last_error is None:
            self.last_error = error
        raw_d = (error - self.last_error) / dt
        alpha = dt / (g.derivative_tau + dt)
        self.derivative += alpha * (raw_d - self.derivative)
        self.last_error = error
        candidate = self.integral + error * dt
        target = g.kp * error + g.ki * candidate + g.kd * self.derivative
        saturated = abs(target) > g.max_articulation
        if not saturated:  # anti-windup: integrate only while the output is not saturated
            self.integral = max(-g.integral_limit, min(g.integral_limit, candidate))
        target = max(-g.max_articulation, min(g.max_articulation, target))
        steer = max(-1.0, min(1.0, g.k_articulation * (target - articulation)))
        slow = not edges_seen or abs(heading_error) > g.slow_heading or abs(articulation) > g.slow_articulation
        speed = g.slow_speed if slow else g.cruise_speed
        return steer, 2.0 * speed / self.max_speed - 1.0

    def act(self, obs: np.ndarray | Mapping[str, np.ndarray]) -> np.ndarray:
        """Action for one observation: ``edges`` (``mine_nav_env.EDGE_LAYOUT``, or ``EDGE_BRANCH_LAYOUT``
        from v2), or the ``both`` mapping, whose raw scan ``BlindTurn.CONTOUR`` and the shield read."""
        scan = None
        if isinstance(obs, Mapping):
            obs, scan = obs["edges"], obs["scan"]
        if self.gains.reads_scan and scan is None:
            raise ValueError(
                "PIDGains.blind_turn='contour' and shield_margin > 0 read the raw scan: act() takes the "
                "observation='both' mapping, from an env at the lidar's full resolution (no scan_beams)"
            )
        o = np.asarray(obs, dtype=np.float64)
        action = self._act(o)
        if scan is None or not self.gains.reads_scan:
            return action
        ranges = np.asarray(scan, dtype=np.float64)[: self._beams[0].shape[0]] * self.range_scale
        blind = self.plan is not None and not self._exit and self._sightings == 0 and not self._chamfer
        if self.gains.blind_turn is BlindTurn.CONTOUR and blind:
            action = self._follow_contour(o, ranges, action)
        if self.gains.shield_margin > 0.0:
            action = self._shield(o, ranges, action)
        return action

    def _shield(self, o: np.ndarray, ranges: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The steering nearest ``action``'s whose rollout keeps both bodies ``shield_margin`` m from
        every return (``PIDGains.shield_margin``); ``action`` itself when none does.

        The rollout drives the articulated kinematics for ``shield_horizon`` s in 0.2 s steps at a
        steady articulation rate (held at the joint's limit), from the front axle's pose now; the
        returns are where the scan saw them, so only walls in view are kept clear."""
        _, cos, sin = self._beams
        hit = ranges < 0.999 * self.range_scale
        if not hit.any():
            return action
        off = self.sensor_ahead - self.l1
        px, py = off + ranges[hit] * cos[hit], ranges[hit] * sin[hit]
        g = self.gains
        commanded = 0.5 * (float(action[1]) + 1.0) * self.max_speed
        v = max(max(o[E.speed], 0.0) * self.max_speed, 0.5 * commanded)
        ahead, behind, width = self.body
        half, margin = 0.5 * width + g.shield_margin, g.shield_margin
        dt = 0.2
        steps = round(g.shield_horizon / dt)
        start = o[E.articulation] * self.max_articulation

        def clear(u: float) -> bool:
            x = y = th = 0.0
            gamma = start
            for _ in range(steps):
                rate = u * self.max_articulation_rate
                if abs(gamma + rate * dt) >= self.max_articulation:
                    rate = 0.0
                th_dot = (v * math.sin(gamma) + self.l2 * rate) / (self.l1 * math.cos(gamma) + self.l2)
                x, y = x + v * dt * math.cos(th), y + v * dt * math.sin(th)
                th, gamma = th + th_dot * dt, gamma + rate * dt
                dx, dy = px - (x - self.l1 * math.cos(th)), py - (y - self.l1 * math.sin(th))  # from the joint
                for heading, lo, hi in ((th, 0.0, ahead + margin), (th - gamma, -behind - margin, 0.0)):
                    c, s = math.cos(heading), math.sin(heading)
                    along, across = c * dx + s * dy, -s * dx + c * dy
                    if np.any((along > lo) & (along < hi) & (np.abs(across) < half)):
                        return False
            return True

        chosen = float(action[0])
        if clear(chosen):
            return action
        for u in sorted(SHIELD_RATES, key=lambda u: abs(u - chosen)):
            if clear(u):
                return np.array([u, action[1]], dtype=np.float32)
        return action

    def _follow_contour(self, o: np.ndarray, ranges: np.ndarray, planned: np.ndarray) -> np.ndarray:
        """``BlindTurn.CONTOUR``: the PID on the distance from a probe ahead to the planned side's wall.

        The probe lies ``contour_probe`` m ahead of the sensor; its distance to the nearest return on
        that side (beams more than ``CONTOUR_CONE`` off dead ahead and astern) is held at
        ``contour_clearance``. Where the wall bends away into a branch, the distance grows and
        the loader bends after it, whatever the branch's angle or its corner's rounding. With no
        return on that side, the plan's action (``planned``) stands."""
        angles, cos, sin = self._beams
        side = self._side
        wall = (
            (ranges < 0.999 * self.range_scale)
            & (side * angles > CONTOUR_CONE)
            & (np.abs(angles) < math.pi - CONTOUR_CONE)
        )
        if not wall.any():
            return planned
        r = ranges[wall]
        distance = float(np.min(np.hypot(r * cos[wall] - self.gains.contour_probe, r * sin[wall])))
        articulation = o[E.articulation] * self.max_articulation
        steer, _ = self._pid(side * (distance - self.gains.contour_clearance), articulation, 0.0, True)
        return np.array([steer, 2.0 * self.gains.slow_speed / self.max_speed - 1.0], dtype=np.float32)

    def _act(self, o: np.ndarray) -> np.ndarray:
        g = self.gains
        lv, rv = o[E.left_valid] > 0.5, o[E.right_valid] > 0.5
        dl, dr = o[E.left_distance] * self.range_scale, o[E.right_distance] * self.range_scale
        al, ar = o[E.left_angle] * HALF_PI, o[E.right_angle] * HALF_PI
        ahead_l, ahead_r = o[E.left_free_ahead] * self.range_scale, o[E.right_free_ahead] * self.range_scale
        articulation = o[E.articulation] * self.max_articulation
        command = int(np.argmax(o[E.command]))  # 0 left, 1 straight, 2 right
        if lv and rv:
            self.half_width = 0.5 * (dl + dr)
        heading = 0.5 * (al + ar) if lv and rv else al if lv else ar if rv else 0.0
        speed = max(o[E.speed], 0.0) * self.max_speed
        self._advance(speed, articulation)
        # v2 observations carry the commanded branch; without it the turn is planned at 90 deg
        sighting = self._sighting(o) if o.shape[0] >= E.size and self.mode is FollowMode.CENTRE else None
        if self.plan is not None:
            aligned = lv and rv and abs(heading) < 0.15
            # the detector reads no run ahead (0) when the wall beside the sensor is a region of
            # its own, as where a mined-out exit narrows to the branch: far enough into the
            # branch, no run on either side means walls that begin just ahead, not ones ending
            unread = g.handover_past > 0 and ahead_l == ahead_r == 0.0 and self._into_branch() > g.handover_past
            running_on = min(ahead_l, ahead_r) > g.handover_free or unread
            if aligned and running_on and self._past_corner():
                self.plan = None
                self._rearm = unread
                self.reset_loop()
            else:
                if sighting is not None and (command == 1) == self._exit and (command != 1 or self._exit_ahead(o)):
                    self._refine(command, sighting)
                return self._pursue(articulation)
        if (
            sighting is not None
            and command == 1
            and (not (lv and rv) or dl + dr > g.chamber_width * self.default_width)
            and self._exit_ahead(o)
        ):
            self._plan_exit(sighting)
            return self._pursue(articulation)
        mode = self.mode
        if mode is FollowMode.CENTRE and command != 1:
            # at a junction follow the wall on the commanded side through it
            mode = FollowMode.LEFT if command == 0 else FollowMode.RIGHT
            open_l = not lv or ahead_l < g.mouth_ahead
            open_r = not rv or ahead_r < g.mouth_ahead
            wall_open = open_l if mode is FollowMode.LEFT else open_r
            # the wall's end was lost early when the observed mouth begins farther on
            is_open = wall_open and not (
                sighting is not None and self._mouth_ahead(sighting, heading) > g.mouth_ahead + g.mouth_slack
            )
            if self._rearm:
                # a plan handed over before the branch's walls were read running on: the next
                # turn waits for the commanded side's wall to run on ahead, then open again
                self._rearm = wall_open
            elif is_open and self.plan is None and (lv or rv):
                # the commanded side opens: lay a virtual centre line that turns 90 deg into the
                # branch turn_delay m ahead, and pursue it (dead reckoning) until the branch is seen
                offset = 0.5 * (dl - dr) if lv and rv else (dl - self.half_width if lv else self.half_width - dr)
                self._lay_plan(offset, heading, 1.0 if mode is FollowMode.LEFT else -1.0)
                return self._pursue(articulation)
        clearance = self.half_width if self.mode is FollowMode.CENTRE else g.clearance
        if mode is FollowMode.CENTRE:
            if lv and rv:
                error = 0.5 * (dl - dr)
            elif lv and not self._widened(dl):
                error = dl - self.half_width
            elif rv and not self._widened(dr):
                error = self.half_width - dr
            else:
                error = 0.0
        elif mode is FollowMode.LEFT:
            error = dl - clearance if lv else (self.half_width - dr if rv else 0.0)
        else:
            error = clearance - dr if rv else (dl - self.half_width if lv else 0.0)
        error += g.look_ahead * math.sin(heading)
        steer, speed = self._pid(error, articulation, heading, lv and rv)
        return np.array([steer, speed], dtype=np.float32)

    def _widened(self, distance: float) -> bool:
        """Does a lone wall stand too far to follow (``lone_wall_jump``)?"""
        jump = self.gains.lone_wall_jump
        return jump > 0 and distance > self.half_width + jump

    def _advance(self, speed: float, articulation: float) -> None:
        """Dead-reckon the front axle in the plan frame from speed and articulation (kinematics).

        Each reading is the state at the end of the step just driven; ``Odometry.STEP_MEAN``
        integrates the step with the mean of it and the previous one (a plan slows the loader by
        a metre a second, and end-of-step speeds put the pose short along its path).
        """
        if self.last_articulation is None:
            self.last_articulation, self.last_speed = articulation, speed
        g_dot = (articulation - self.last_articulation) / self.dt
        if self.gains.odometry is Odometry.STEP_MEAN:
            g, v = 0.5 * (articulation + self.last_articulation), 0.5 * (speed + self.last_speed)
        else:
            g, v = articulation, speed
        self.last_articulation, self.last_speed = articulation, speed
        x, y, th = self.pose
        rate = (v * math.sin(g) + self.l2 * g_dot) / (self.l1 * math.cos(g) + self.l2)
        th_mid = th + 0.5 * rate * self.dt
        self.pose = np.array(
            [x + v * self.dt * math.cos(th_mid), y + v * self.dt * math.sin(th_mid), th + rate * self.dt]
        )

    def _lay_plan(self, offset: float, road_heading: float, side: float) -> None:
        """Plan frame: the front axle at the origin facing +x; the roadway centre line ``offset`` m
        to the left, at ``road_heading``; the branch turns off by 90 deg towards ``side``."""
        g = self.gains
        self.pose = np.zeros(3)
        c, s = math.cos(road_heading), math.sin(road_heading)
        n = np.array([-s, c])
        d = np.array([c, s])
        origin = offset * n  # the centre line's point abeam of the axle (approximately)
        corner = origin + (self.sensor_ahead - self.l1 + g.turn_delay) * d
        branch = side * n
        self.plan = np.array([origin - 5.0 * d, corner, corner + 30.0 * branch])
        self._corner = self._base = corner
        self._side, self._chamfer = side, False
        self._line_t: float | None = None
        self._on_line = False
        self._drift, self._axis, self._sightings, self._exit = (origin, d), math.atan2(branch[1], branch[0]), 0, False

    # -------------------------------------------------------------- the observed branch (v2)

    def _sighting(self, o: np.ndarray) -> Sighting | None:
        """The commanded branch of a v2 observation in the plan frame, or None when none is in view.
        Before a plan, the plan frame is the front axle's own."""
        if o[E.branch_valid] < 0.5:
            return None
        x, y, th = self.pose if self.plan is not None else (0.0, 0.0, 0.0)
        c, s = math.cos(th), math.sin(th)

        def point(bearing: float, rng: float) -> np.ndarray:
            # the sensor lies sensor_ahead - l1 ahead of the front axle, looking along the front body
            px, py = self.sensor_ahead - self.l1 + rng * math.cos(bearing), rng * math.sin(bearing)
            return np.array([x + c * px - s * py, y + s * px + c * py])

        scale = self.range_scale
        return Sighting(
            point(o[E.branch_bearing] * math.pi, o[E.branch_range] * scale),
            o[E.branch_width] * scale,
            th + o[E.branch_axis] * math.pi,
            bool(o[E.branch_axis_walls] > 0.5),
            point(o[E.branch_line_bearing] * math.pi, o[E.branch_line_range] * scale),
        )

    def _mouth_ahead(self, sighting: Sighting, road_heading: float) -> float:
        """How far ahead of the sensor, along the drift, the observed mouth's near end lies, m (before a plan)."""
        d = np.array([math.cos(road_heading), math.sin(road_heading)])
        return float(sighting.mouth @ d) - 0.5 * sighting.width - (self.sensor_ahead - self.l1)

    def _exit_ahead(self, o: np.ndarray) -> bool:
        """Is the opening ahead a chamber's exit: within ``exit_cone_deg`` of the heading, its axis
        too, and about as wide as the drift? (Drawpoints make gaps in walls across the heading.)"""
        cone = math.radians(self.gains.exit_cone_deg) / math.pi
        width = o[E.branch_width] * self.range_scale / self.default_width
        return abs(o[E.branch_bearing]) < cone and abs(o[E.branch_axis]) < cone and 0.6 < width < 2.5

    def _plan_exit(self, sighting: Sighting) -> None:
        """Straight on across a chamber: aim along the axis through the opening ahead."""
        self.pose = np.zeros(3)
        self._drift, self._axis, self._sightings, self._exit = (np.zeros(2), np.zeros(2)), sighting.axis, 1, True
        self._corner = sighting.mouth
        self._replan()

    def _refine(self, command: int, sighting: Sighting) -> None:
        """Fold a new sighting into the plan (a running mean, each weighing at least ``branch_weight``)
        until the front axle is within ``branch_freeze`` m of the corner.

        A turn keeps the corner's timing from the commanded side's opening (the mouth's ends move
        as it comes into view, and where a turn is mined out its near corner is rounded off) and
        takes the branch's direction from its walls. The corner moves along the drift as the
        route's arc does with the turn's angle a: its tangent, a drift width times tan(a/2), is one
        drift width at 90 deg, to which ``turn_delay`` is tuned (by ``turn_shift`` of the change).
        Where the branch's centre line, placed from its wall, crosses the drift ``line_lead`` m or
        more before that corner (a sharp mouth opens later than a mined-out one), or anywhere
        before it for a branch within ``square_cone_deg`` of square, the corner moves there and
        the turn is rounded (``turn_radius``). Walls seen beyond a mouth wider than
        ``wall_mouth_ratio`` drift widths are not taken (a slashed corner's chamfer). A stope's
        exit plan follows the mouth and its axis.
        """
        g = self.gains
        self._chamfer |= sighting.walls and not self._wall_fits(sighting.width)
        if math.hypot(self.pose[0] - self._corner[0], self.pose[1] - self._corner[1]) < g.branch_freeze:
            return
        mouth, width, axis, walls, line = sighting
        w = max(1.0 / (self._sightings + 1), g.branch_weight)
        d = self._drift[1]
        if self._exit:
            if walls:
                self._axis += w * wrap_angle(axis - self._axis)
            self._corner = self._corner + w * (mouth - self._corner)
        elif walls and _on_side(d, axis, command) and self._wall_fits(width):
            self._axis += w * wrap_angle(axis - self._axis)
            # where the branch's centre line (placed from its wall) crosses the drift, along it
            origin = self._drift[0]
            a = np.array([math.cos(self._axis), math.sin(self._axis)])
            den = d[0] * a[1] - d[1] * a[0]
            if abs(den) > 0.34:  # more than 20 deg off the drift
                t = float(((line - origin) @ np.array([a[1], -a[0]])) / den)
                self._line_t = t if self._line_t is None else self._line_t + w * (t - self._line_t)
            self._shift_corner()
        else:
            return
        self._sightings += 1
        self._replan()

    def _wall_fits(self, width: float) -> bool:
        """Is a mouth ``width`` m wide narrow enough to take its branch wall's direction (``wall_mouth_ratio``)?"""
        ratio = self.gains.wall_mouth_ratio
        return ratio <= 0.0 or width <= ratio * self.default_width

    def _shift_corner(self) -> None:
        """The turn's corner for the planned branch direction (see :meth:`_refine`)."""
        d = self._drift[1]
        turn = abs(wrap_angle(self._axis - math.atan2(d[1], d[0])))
        turn = min(max(turn, math.radians(30.0)), math.radians(150.0))
        shift = self.gains.turn_shift * 2.0 * self.half_width * (1.0 - math.tan(0.5 * turn))
        self._corner = self._base - shift * d
        self._on_line = False
        if self._line_t is not None:
            along = float((self._corner - self._drift[0]) @ d)
            square = abs(turn - HALF_PI) < math.radians(self.gains.square_cone_deg)
            if self._line_t < along - (0.0 if square else self.gains.line_lead):
                self._corner = self._drift[0] + self._line_t * d
                self._on_line = True

    def _replan(self) -> None:
        a = np.array([math.cos(self._axis), math.sin(self._axis)])
        c = self._corner
        if self._exit:
            self.plan = np.array([self.pose[:2], c - 6.0 * a, c, c + 30.0 * a])
        else:
            origin, d = self._drift
            corner = rounded_corner(c, d, a, self.gains.turn_radius) if self._on_line else [c]
            self.plan = np.array([origin - 5.0 * d, *corner, c + 30.0 * a])

    def _past_corner(self) -> bool:
        x, y, _ = self.pose
        return bool(np.hypot(x - self._corner[0], y - self._corner[1]) > 4.0)

    def _into_branch(self) -> float:
        """How far the front axle has come past the corner along the planned branch, m."""
        return float((self.pose[:2] - self._corner) @ np.array([math.cos(self._axis), math.sin(self._axis)]))

    def _pursue(self, articulation: float) -> np.ndarray:
        """Pure pursuit of the plan from the front axle (as the oracle does on the true route)."""
        g = self.gains
        x, y, th = self.pose
        pts = self.plan
        seg = np.hypot(*np.diff(pts, axis=0).T)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        # progress: projection on the polyline
        best, best_s = np.inf, 0.0
        for i in range(len(pts) - 1):
            a, e = pts[i], pts[i + 1] - pts[i]
            t = min(1.0, max(0.0, float(((x - a[0]) * e[0] + (y - a[1]) * e[1]) / (seg[i] ** 2))))
            q = a + t * e
            dist = math.hypot(x - q[0], y - q[1])
            if dist < best:
                best, best_s = dist, cum[i] + t * seg[i]
        s_t = min(best_s + g.pursuit_distance, cum[-1])
        tx, ty = np.interp(s_t, cum, pts[:, 0]), np.interp(s_t, cum, pts[:, 1])
        steer = pursuit_steer((x, y, th), (tx, ty), articulation, self.l1, self.l2, g)
        return np.array([steer, 2.0 * g.slow_speed / self.max_speed - 1.0], dtype=np.float32)


def rounded_corner(corner: np.ndarray, d: np.ndarray, a: np.ndarray, radius: float) -> list[np.ndarray]:
    """Points every 10 deg or less of the arc that rounds a corner from unit direction ``d`` into
    ``a``: of ``radius`` m, smaller where its tangents would be longer than that (turns over 90
    deg); the corner itself for radius 0."""
    turn = math.atan2(d[0] * a[1] - d[1] * a[0], float(d @ a))
    if radius <= 0 or abs(turn) < 1e-3:
        return [corner]
    r = min(radius, radius / math.tan(0.5 * abs(turn)))
    t = r * math.tan(0.5 * abs(turn))
    side = 1.0 if turn > 0 else -1.0
    start = corner - t * d
    centre = start + side * r * np.array([-d[1], d[0]])
    phi0 = math.atan2(start[1] - centre[1], start[0] - centre[0])
    steps = max(2, int(abs(turn) / math.radians(10.0)) + 1)
    return [
        centre + r * np.array([math.cos(phi0 + turn * k / steps), math.sin(phi0 + turn * k / steps)])
        for k in range(steps + 1)
    ]


def _on_side(d: np.ndarray, axis: float, command: int) -> bool:
    """Does a branch along ``axis`` turn off a drift along ``d`` to the commanded side, by 20-160 deg?"""
    cross = d[0] * math.sin(axis) - d[1] * math.cos(axis)  # sin of the turn, left +
    return cross > math.sin(math.radians(20.0)) if command == 0 else cross < -math.sin(math.radians(20.0))


class OracleFollower:
    """Reference controller on ground truth: pure pursuit of the true route from the front axle.

    Reads the env's public ``scenario`` (the route) and ``info`` (pose, progress, articulation);
    the speed law and the articulation loop are the PID follower's. The pursuit origin is the
    front axle, the point that moves along the front body's heading, and the desired
    articulation inverts the articulated kinematics, curvature = sin g / (L1 cos g + L2).
    """

    def __init__(self, env: Any, gains: PIDGains | None = None, look_ahead: float = 5.0) -> None:
        cfg = env.unwrapped.config
        _require_rate_steering(cfg, "the oracle")
        self.env, self.gains, self.look_ahead = env, gains or PIDGains(), look_ahead
        self.max_speed = cfg.vehicle.max_speed
        self.l1, self.l2 = cfg.vehicle.front_axle_to_joint, cfg.vehicle.rear_axle_to_joint

    @classmethod
    def for_env(cls, env: Any, gains: PIDGains | None = None) -> OracleFollower:
        return cls(env, gains)

    def reset(self) -> None:
        route = self.env.unwrapped.scenario.route
        self._route = route
        self._s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(route, axis=0).T))])

    def act_info(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        g = self.gains
        x, y, th = info["pose"]
        c, sn = math.cos(th), math.sin(th)
        ax, ay = x + self.l1 * c, y + self.l1 * sn
        s = min(float(info["progress"]) + self.l1 + self.look_ahead, self._s[-1])
        tx, ty = np.interp(s, self._s, self._route[:, 0]), np.interp(s, self._s, self._route[:, 1])
        articulation = float(info["articulation"])
        steer = pursuit_steer((ax, ay, th), (tx, ty), articulation, self.l1, self.l2, g)
        slow = abs(float(info["heading_error"])) > g.slow_heading or abs(articulation) > g.slow_articulation
        speed = g.slow_speed if slow else g.cruise_speed
        return np.array([steer, 2.0 * speed / self.max_speed - 1.0], dtype=np.float32)
