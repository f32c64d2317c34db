"""``PIDFollower``: the wall loop, the junction plan, the blind turn and the shield, composed."""

from __future__ import annotations

import math
from collections.abc import Mapping
from enum import StrEnum
from typing import Any

import numpy as np

from mine_nav_common.layout import Field, Layout
from mine_nav_common.options import enum_value
from mine_nav_env import EDGE_BRANCH_LAYOUT as E
from mine_nav_env import EDGE_LAYOUT, LidarConfig, VehicleConfig

from .gains import EDGES_ONLY, BlindTurn, PIDGains
from .loop import WallLoop
from .plan import HALF_PI, JunctionPlan
from .shield import Beams, CollisionShield, ContourSteering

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


class FollowMode(StrEnum):
    """What the follower tracks."""

    CENTRE = "centre"
    LEFT = "left"
    RIGHT = "right"


def require_rate_steering(cfg: Any, who: str) -> None:
    """``who`` commands articulation rates: an env with ``steering='angle'`` raises."""
    if cfg.steering != "rate":
        raise ValueError(f"{who} commands articulation rates: needs steering='rate', got {cfg.steering!r}")


class PIDFollower:
    """Reactive wall/centre follower. Call :meth:`reset` per episode, :meth:`act` per step.

    It reads the ``edges`` observation of ``MineNav`` (wall distances and angles per side, own
    speed and articulation, the route command and, since ``MineNav-v2``, the commanded branch);
    given the ``both`` observation, also the raw scan. Its parts: the wall loop (``WallLoop``)
    follows the roadway's centre, or at a junction the commanded side's wall; when that wall opens
    into the mouth, the junction plan (``JunctionPlan``) lays a centre line into the branch and
    pursues it by dead reckoning until both walls of the branch are seen aligned ahead. Until a
    wall of the branch is taken, the blind turn (``ContourSteering``, with the raw scan) steers
    along the commanded side's wall; last, the shield (``CollisionShield``) keeps both bodies clear
    of the scan's returns. Straight on, where the walls stand wider than the drift (a stope) or
    out of view, the plan aims along the axis of the opening ahead.

    ``vehicle`` and ``lidar`` are the machine it drives (``for_env`` takes them from an env);
    ``reads_scan``: the observations will be the ``both`` mapping at the lidar's full resolution,
    which the default gains need; without it they are ``EDGES_ONLY``, the follower of the
    ``edges`` observation alone. ``design_width``: the roadway width it assumes until it sees one, m.
    """

    def __init__(
        self,
        gains: PIDGains | None = None,
        mode: FollowMode | str = FollowMode.CENTRE,
        *,
        vehicle: VehicleConfig | None = None,
        lidar: LidarConfig | None = None,
        dt: float = 0.1,
        design_width: float = 5.0,
        reads_scan: bool = False,
    ) -> None:
        if gains is not None and gains.reads_scan and not reads_scan:
            raise ValueError(
                "PIDGains.blind.mode='contour' and shield.margin > 0 read the raw scan: give reads_scan=True"
            )
        self.gains = g = gains or (PIDGains() if reads_scan else EDGES_ONLY)
        self.mode = enum_value(FollowMode, mode, "mode")
        self.vehicle, self.lidar = vehicle or VehicleConfig(), lidar or LidarConfig()
        self.dt, self.design_width = dt, design_width
        self.range_scale = self.lidar.range_max
        self.max_articulation = self.vehicle.max_articulation
        self.loop = WallLoop(g.loop, g.speed, dt, self.vehicle.max_speed)
        slow = self.loop.speed_action(g.speed.slow)
        self.junction = JunctionPlan(
            g.plan, g.loop, self.vehicle, dt=dt, range_scale=self.range_scale, sensor_ahead=self.lidar.mount_x,
            design_width=design_width, slow_action=slow,
        )  # fmt: skip
        self.beams = Beams(self.lidar) if reads_scan else None
        self.contour = ContourSteering(g.blind, self.beams, self.loop, slow) if reads_scan else None
        self.shield = CollisionShield(g.shield, self.beams, self.vehicle, self.lidar.mount_x) if reads_scan else None
        self._contour_on = g.blind.mode is BlindTurn.CONTOUR
        self._shield_on = g.shield.margin > 0.0
        self.reset()

    @classmethod
    def for_env(
        cls, env: Any, gains: PIDGains | None = None, mode: FollowMode | str = FollowMode.CENTRE
    ) -> PIDFollower:
        """A follower of an env's machine (its public config: vehicle, lidar, control period)."""
        return cls.for_config(env.unwrapped.config, gains, mode)

    @classmethod
    def for_config(
        cls, cfg: Any, gains: PIDGains | None = None, mode: FollowMode | str = FollowMode.CENTRE
    ) -> PIDFollower:
        """A follower of a ``mine_nav_env.EnvConfig``'s machine; it commands articulation rates.

        ``BlindTurn.CONTOUR`` and the shield read the raw scan, which an env gives with
        ``observation="both"`` at the lidar's full resolution (no ``scan_beams``). Without
        ``gains``, the follower takes the defaults on such an env and ``EDGES_ONLY`` on any other;
        gains that read the scan raise on another.
        """
        require_rate_steering(cfg, "the PID follower")
        reads_scan = cfg.observation.value == "both" and cfg.scan_beams is None
        if gains is not None and gains.reads_scan and not reads_scan:
            raise ValueError(
                "PIDGains.blind.mode='contour' and shield.margin > 0 read the raw scan: need an env with "
                f"observation='both' and scan_beams=None, got observation={cfg.observation.value!r}, "
                f"scan_beams={cfg.scan_beams!r} (or use the 'classic' gains, EDGES_ONLY)"
            )
        return cls(
            gains,
            mode,
            vehicle=cfg.vehicle,
            lidar=cfg.lidar,
            dt=cfg.physics.dt,
            design_width=cfg.roadway.design_width,
            reads_scan=reads_scan,
        )

    def reset(self) -> None:
        self.loop.reset()
        self.junction.reset()
        self.half_width = self.design_width / 2.0
        self._rearm = False

    @property
    def plan(self) -> np.ndarray | None:
        """The junction plan's virtual centre line (plan frame), or None between junctions."""
        return self.junction.path

    def memory(self) -> np.ndarray:
        """The follower's memory (float32, laid out as ``MEMORY_LAYOUT``), after :meth:`act`.

        A junction manoeuvre's flag (1 while pursuing a planned turn), then, during one, the
        front axle's dead-reckoned position relative to the planned corner (/10 m) and heading
        in the plan frame (rad); last the half-width estimate (/5 m). A residual policy reads
        these, since what the PID will do next depends on them, not only on the observation.
        """
        return self.junction.memory(self.half_width)

    def act(self, obs: np.ndarray | Mapping[str, np.ndarray]) -> np.ndarray:
        """Action for one observation: ``edges`` (``mine_nav_env.EDGE_LAYOUT``, or ``EDGE_BRANCH_LAYOUT``
        from v2), or the ``both`` mapping, whose raw scan the blind turn and the shield read."""
        scan = None
        if type(obs) is dict or isinstance(obs, Mapping):
            obs, scan = obs["edges"], obs["scan"]
        reads_scan = self._contour_on or self._shield_on
        if reads_scan and scan is None:
            raise ValueError(
                "PIDGains.blind.mode='contour' and shield.margin > 0 read the raw scan: act() takes the "
                "observation='both' mapping, from an env at the lidar's full resolution (no scan_beams)"
            )
        o = np.asarray(obs, dtype=np.float64)
        action = self._act(o)
        if scan is None or not reads_scan:
            return action
        j = self.junction
        if self._contour_on and j.path is not None and not j.exit and j.sightings == 0 and not j.chamfer:
            ranges = np.asarray(scan, dtype=np.float64)[: len(self.beams)] * self.range_scale
            action = self.contour.steer(ranges, j.side, o[E.articulation] * self.max_articulation, action)
        if self._shield_on:
            action = self.shield.check(o, np.asarray(scan), action)
        return action

    def _act(self, o: np.ndarray) -> np.ndarray:
        """The wall loop and the junction plan on the edges observation."""
        g, j = self.gains, self.junction
        lv, rv = o[E.left_valid] > 0.5, o[E.right_valid] > 0.5
        dl, dr = o[E.left_distance] * self.range_scale, o[E.right_distance] * self.range_scale
        al, ar = o[E.left_angle] * HALF_PI, o[E.right_angle] * HALF_PI
        ahead_l, ahead_r = o[E.left_free_ahead] * self.range_scale, o[E.right_free_ahead] * self.range_scale
        articulation = o[E.articulation] * self.max_articulation
        command = int(np.argmax(o[E.command]))  # 0 left, 1 straight, 2 right
        if lv and rv:
            self.half_width = 0.5 * (dl + dr)
        heading = 0.5 * (al + ar) if lv and rv else al if lv else ar if rv else 0.0
        speed = max(o[E.speed], 0.0) * self.vehicle.max_speed
        j.advance(speed, articulation)
        # v2 observations carry the commanded branch; without it the turn is planned at 90 deg
        sighting = j.sighting(o) if o.shape[0] >= E.size and self.mode is FollowMode.CENTRE else None
        if j.path is not None:
            aligned = lv and rv and abs(heading) < 0.15
            # the detector reads no run ahead (0) when the wall beside the sensor is a region of
            # its own, as where a mined-out exit narrows to the branch: far enough into the
            # branch, no run on either side means walls that begin just ahead, not ones ending
            past = g.plan.handover_past
            unread = past > 0 and ahead_l == ahead_r == 0.0 and j.into_branch() > past
            running_on = min(ahead_l, ahead_r) > g.plan.handover_free or unread
            if aligned and running_on and j.past_corner():
                j.path = None
                self._rearm = unread
                self.loop.reset()
            else:
                if sighting is not None and (command == 1) == j.exit and (command != 1 or j.exit_ahead(o)):
                    j.refine(command, sighting, self.half_width)
                return j.pursue(articulation)
        if (
            sighting is not None
            and command == 1
            and (not (lv and rv) or dl + dr > g.plan.chamber_width * self.design_width)
            and j.exit_ahead(o)
        ):
            j.lay_exit(sighting)
            return j.pursue(articulation)
        mode = self.mode
        if mode is FollowMode.CENTRE and command != 1:
            # at a junction follow the wall on the commanded side through it
            mode = FollowMode.LEFT if command == 0 else FollowMode.RIGHT
            open_l = not lv or ahead_l < g.plan.mouth_ahead
            open_r = not rv or ahead_r < g.plan.mouth_ahead
            wall_open = open_l if mode is FollowMode.LEFT else open_r
            # the wall's end was lost early when the observed mouth begins farther on
            is_open = wall_open and not (
                sighting is not None and j.mouth_ahead(sighting, heading) > g.plan.mouth_ahead + g.plan.mouth_slack
            )
            if self._rearm:
                # a plan handed over before the branch's walls were read running on: the next
                # turn waits for the commanded side's wall to run on ahead, then open again
                self._rearm = wall_open
            elif is_open and j.path is None and (lv or rv):
                # the commanded side opens: lay a virtual centre line that turns 90 deg into the
                # branch turn_delay m ahead, and pursue it (dead reckoning) until the branch is seen
                offset = 0.5 * (dl - dr) if lv and rv else (dl - self.half_width if lv else self.half_width - dr)
                j.lay(offset, heading, 1.0 if mode is FollowMode.LEFT else -1.0)
                return j.pursue(articulation)
        clearance = self.half_width if self.mode is FollowMode.CENTRE else g.loop.clearance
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
        error += g.loop.look_ahead * math.sin(heading)
        steer, speed_action = self.loop.step(error, articulation, heading, lv and rv)
        return np.array([steer, speed_action], dtype=np.float32)

    def _widened(self, distance: float) -> bool:
        """Does a lone wall stand too far to follow (``lone_wall_jump``)?"""
        jump = self.gains.loop.lone_wall_jump
        return jump > 0 and distance > self.half_width + jump


__all__ = ["EDGE_LAYOUT", "MEMORY_LAYOUT", "FollowMode", "PIDFollower", "require_rate_steering"]
