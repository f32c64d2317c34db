"""The junction plan: a virtual centre line through a junction, pursued by dead reckoning.

When the commanded side opens, the follower lays a centre line that turns 90 deg into the branch
``turn_delay`` m ahead, and pursues it from its front axle, tracking the axle's pose by dead
reckoning (speed and articulation through the articulated kinematics). On a v2 observation each
sighting of the commanded branch refines it: the branch's walls give the turn's direction and move
its corner with the angle, and a sharp mouth's centre line moves the corner back to where the
branch leaves (at a square crosscut wherever it lies before the corner, the turn then rounded).
Straight on across a chamber, the plan aims along the axis of the opening ahead.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mine_nav_common.angles import wrap_angle
from mine_nav_env import EDGE_BRANCH_LAYOUT as E
from mine_nav_env import VehicleConfig
from mine_nav_env.sim.geometry import cumulative_length

from .gains import LoopGains, Odometry, PlanGains
from .loop import pursuit_steer

HALF_PI = 0.5 * math.pi


class Sighting(NamedTuple):
    """The commanded branch of a v2 observation, in the plan frame (m, rad)."""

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


class JunctionPlan:
    """The plan and the dead-reckoned front axle (``pose``, in the plan's frame).

    ``path`` is the virtual centre line (None: no plan); ``advance`` every step, ``lay`` or
    ``lay_exit`` to begin one, ``refine`` with each sighting, ``pursue`` for the action.
    """

    def __init__(
        self,
        gains: PlanGains,
        loop: LoopGains,
        vehicle: VehicleConfig,
        *,
        dt: float,
        range_scale: float,
        sensor_ahead: float,
        design_width: float,
        slow_action: float,
    ) -> None:
        self.gains, self.loop, self.vehicle = gains, loop, vehicle
        self.dt, self.range_scale, self.sensor_ahead = dt, range_scale, sensor_ahead
        self.design_width, self.slow_action = design_width, slow_action
        self.l1 = vehicle.front_axle_to_joint
        self.reset()

    def reset(self) -> None:
        self.path: np.ndarray | None = None  # virtual centre line through a junction, plan frame
        self.pose = np.zeros(3)  # front-axle pose (x, y, heading) in the plan frame
        self.last_articulation: float | None = None
        self.last_speed = 0.0
        self.side = 0.0  # the planned turn's side: 1 left, -1 right
        self.chamfer = False  # the plan's mouth was too wide to take its branch wall (wall_mouth_ratio)
        self.sightings = 0
        self.exit = False
        self.corner = np.zeros(2)
        self._line_t: float | None = None
        self._on_line = False

    def advance(self, speed: float, articulation: float) -> None:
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
        rate = self.vehicle.heading_rate(v, g, g_dot)
        th_mid = th + 0.5 * rate * self.dt
        self.pose = np.array(
            [x + v * self.dt * math.cos(th_mid), y + v * self.dt * math.sin(th_mid), th + rate * self.dt]
        )

    def lay(self, offset: float, road_heading: float, side: float) -> None:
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
        self.path = np.array([origin - 5.0 * d, corner, corner + 30.0 * branch])
        self.corner = self._base = corner
        self.side, self.chamfer = side, False
        self._line_t: float | None = None
        self._on_line = False
        self._drift, self._axis, self.sightings, self.exit = (origin, d), math.atan2(branch[1], branch[0]), 0, False

    def memory(self, half_width: float) -> np.ndarray:
        """``MEMORY_LAYOUT``'s values: the plan's flag, the front axle from its corner and heading,
        and the half-width estimate (m)."""
        hw = half_width / 5.0
        if self.path is None:
            return np.array([0.0, 0.0, 0.0, 0.0, hw], dtype=np.float32)
        x, y, th = self.pose
        cx, cy = self.corner
        return np.array([1.0, (x - cx) / 10.0, (y - cy) / 10.0, th, hw], dtype=np.float32)

    # -------------------------------------------------------------- the observed branch (v2)

    def sighting(self, o: np.ndarray) -> Sighting | None:
        """The commanded branch of a v2 observation in the plan frame, or None when none is in view.
        Before a plan, the plan frame is the front axle's own."""
        if o[E.branch_valid] < 0.5:
            return None
        x, y, th = self.pose if self.path is not None else (0.0, 0.0, 0.0)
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

    def mouth_ahead(self, sighting: Sighting, road_heading: float) -> float:
        """How far ahead of the sensor, along the drift, the observed mouth's near end lies, m (before a plan)."""
        d = np.array([math.cos(road_heading), math.sin(road_heading)])
        return float(sighting.mouth @ d) - 0.5 * sighting.width - (self.sensor_ahead - self.l1)

    def exit_ahead(self, o: np.ndarray) -> bool:
        """Is the opening ahead a chamber's exit: within ``exit_cone_deg`` of the heading, its axis
        too, and about as wide as the drift? (Drawpoints make gaps in walls across the heading.)"""
        cone = math.radians(self.gains.exit_cone_deg) / math.pi
        width = o[E.branch_width] * self.range_scale / self.design_width
        return abs(o[E.branch_bearing]) < cone and abs(o[E.branch_axis]) < cone and 0.6 < width < 2.5

    def lay_exit(self, sighting: Sighting) -> None:
        """Straight on across a chamber: aim along the axis through the opening ahead."""
        self.pose = np.zeros(3)
        self._drift, self._axis, self.sightings, self.exit = (np.zeros(2), np.zeros(2)), sighting.axis, 1, True
        self.corner = sighting.mouth
        self._replan()

    def refine(self, command: int, sighting: Sighting, half_width: float) -> None:
        """Fold a new sighting into the plan (a running mean, each weighing at least ``branch_weight``)
        until the front axle is within ``branch_freeze`` m of the corner.

        A turn keeps the corner's timing from the commanded side's opening (the mouth's ends move
        as it comes into view, and where a turn is mined out its near corner is rounded off) and
        takes the branch's direction from its walls. The corner moves along the drift as the
        route's arc does with the turn's angle a: its tangent, a drift width times tan(a/2), is one
        drift width at 90 deg, to which ``turn_delay`` is tuned (by ``turn_shift`` of the change;
        the drift width is twice ``half_width``, the follower's estimate, m). Where the branch's
        centre line, placed from its wall, crosses the drift ``line_lead`` m or more before that
        corner (a sharp mouth opens later than a mined-out one), or anywhere before it for a branch
        within ``square_cone_deg`` of square, the corner moves there and the turn is rounded
        (``turn_radius``). Walls seen beyond a mouth wider than ``wall_mouth_ratio`` drift widths
        are not taken (a slashed corner's chamfer). A stope's exit plan follows the mouth and its axis.
        """
        g = self.gains
        self.chamfer |= sighting.walls and not self._wall_fits(sighting.width)
        if math.hypot(self.pose[0] - self.corner[0], self.pose[1] - self.corner[1]) < g.branch_freeze:
            return
        mouth, width, axis, walls, line = sighting
        w = max(1.0 / (self.sightings + 1), g.branch_weight)
        d = self._drift[1]
        if self.exit:
            if walls:
                self._axis += w * wrap_angle(axis - self._axis)
            self.corner = self.corner + w * (mouth - self.corner)
        elif walls and _on_side(d, axis, command) and self._wall_fits(width):
            self._axis += w * wrap_angle(axis - self._axis)
            # where the branch's centre line (placed from its wall) crosses the drift, along it
            origin = self._drift[0]
            a = np.array([math.cos(self._axis), math.sin(self._axis)])
            den = d[0] * a[1] - d[1] * a[0]
            if abs(den) > 0.34:  # more than 20 deg off the drift
                t = float(((line - origin) @ np.array([a[1], -a[0]])) / den)
                self._line_t = t if self._line_t is None else self._line_t + w * (t - self._line_t)
            self._shift_corner(half_width)
        else:
            return
        self.sightings += 1
        self._replan()

    def _wall_fits(self, width: float) -> bool:
        """Is a mouth ``width`` m wide narrow enough to take its branch wall's direction (``wall_mouth_ratio``)?"""
        ratio = self.gains.wall_mouth_ratio
        return ratio <= 0.0 or width <= ratio * self.design_width

    def _shift_corner(self, half_width: float) -> None:
        """The turn's corner for the planned branch direction (see :meth:`refine`)."""
        d = self._drift[1]
        turn = abs(wrap_angle(self._axis - math.atan2(d[1], d[0])))
        turn = min(max(turn, math.radians(30.0)), math.radians(150.0))
        shift = self.gains.turn_shift * 2.0 * half_width * (1.0 - math.tan(0.5 * turn))
        self.corner = self._base - shift * d
        self._on_line = False
        if self._line_t is not None:
            along = float((self.corner - self._drift[0]) @ d)
            square = abs(turn - HALF_PI) < math.radians(self.gains.square_cone_deg)
            if self._line_t < along - (0.0 if square else self.gains.line_lead):
                self.corner = self._drift[0] + self._line_t * d
                self._on_line = True

    def _replan(self) -> None:
        a = np.array([math.cos(self._axis), math.sin(self._axis)])
        c = self.corner
        if self.exit:
            self.path = np.array([self.pose[:2], c - 6.0 * a, c, c + 30.0 * a])
        else:
            origin, d = self._drift
            corner = rounded_corner(c, d, a, self.gains.turn_radius) if self._on_line else [c]
            self.path = np.array([origin - 5.0 * d, *corner, c + 30.0 * a])

    def past_corner(self) -> bool:
        x, y, _ = self.pose
        return bool(np.hypot(x - self.corner[0], y - self.corner[1]) > 4.0)

    def into_branch(self) -> float:
        """How far the front axle has come past the corner along the planned branch, m."""
        return float((self.pose[:2] - self.corner) @ np.array([math.cos(self._axis), math.sin(self._axis)]))

    def pursue(self, articulation: float) -> np.ndarray:
        """Pure pursuit of the plan from the front axle (as the oracle does on the true route), at the slow speed."""
        x, y, th = self.pose
        pts = self.path
        seg = np.hypot(*np.diff(pts, axis=0).T)
        cum = cumulative_length(pts)
        # progress: the projection on the polyline (the route's, World.route_state, works on the
        # route; the plan's three or four points are projected here with its own arithmetic)
        best, best_s = np.inf, 0.0
        for i in range(len(pts) - 1):
            a, e = pts[i], pts[i + 1] - pts[i]
            t = min(1.0, max(0.0, float(((x - a[0]) * e[0] + (y - a[1]) * e[1]) / (seg[i] ** 2))))
            q = a + t * e
            dist = math.hypot(x - q[0], y - q[1])
            if dist < best:
                best, best_s = dist, cum[i] + t * seg[i]
        s_t = min(best_s + self.gains.pursuit_distance, cum[-1])
        tx, ty = np.interp(s_t, cum, pts[:, 0]), np.interp(s_t, cum, pts[:, 1])
        steer = pursuit_steer((x, y, th), (tx, ty), articulation, self.vehicle, self.loop)
        return np.array([steer, self.slow_action], dtype=np.float32)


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
