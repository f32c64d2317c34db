"""The simulated world: a roadway's walls, the articulated loader in a pymunk space, its lidar."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numba
import numpy as np
import pymunk

from mine_nav_common.angles import wrap_angle
from mine_nav_common.options import integer, positive

from . import lidar
from .contact import ContactModel
from .geometry import cumulative_length, project_on_route
from .scenario import Command, Scenario
from .vehicle import ArticulatedVehicle, VehicleConfig


@dataclass(frozen=True)
class PhysicsConfig:
    """Integration rates and wall contact geometry."""

    control_hz: float = 10.0
    """Control (env step) rate, Hz."""
    substeps: int = 2
    """Physics sub-steps per control step."""
    wall_thickness: float = 0.2
    """Thickness of the wall segments for contact, m: contact is a body within half of it of a wall line."""
    exact_placement: bool = True
    """The loader is placed with its joint exactly at the start pose. False reproduces ``MineNav-v0``,
    which turned each body about its centre of mass after placing it, so that at a start heading
    h the two bodies began apart at the joint (by the loader's length x sin(h/2)) and the joint
    off the start until the pivot pulled them together."""

    def __post_init__(self) -> None:
        positive(self, "control_hz", "wall_thickness")
        integer(self, "substeps", 1, 100)

    @property
    def dt(self) -> float:
        """Control period, s."""
        return 1.0 / self.control_hz


@numba.njit(cache=True, error_model="numpy")
def wall_truth(segs, sx, sy, sth, range_max):
    """Distance and angle of the walls hit by the beams at +90 deg (left) and -90 deg (right)
    in the sensor frame: (left d, left angle, right d, right angle), m and rad, NaN for none."""
    c, s = math.cos(sth), math.sin(sth)
    best = np.array([range_max, range_max])  # left, right
    which = np.array([-1, -1])
    for j in range(segs.shape[0]):
        # the end points' x in the sensor frame: the segment must cross the sensor's y axis
        ax = c * (segs[j, 0] - sx) + s * (segs[j, 1] - sy)
        bx = c * (segs[j, 2] - sx) + s * (segs[j, 3] - sy)
        if ax * bx > 0.0:
            continue
        ex = bx - ax
        if ex == 0.0:
            continue
        ay = -s * (segs[j, 0] - sx) + c * (segs[j, 1] - sy)
        by = -s * (segs[j, 2] - sx) + c * (segs[j, 3] - sy)
        yc = ay - ax / ex * (by - ay)  # where it crosses the y axis
        side = 0 if yc > 0.0 else 1
        if 0.0 < abs(yc) < best[side]:
            best[side] = abs(yc)
            which[side] = j
    out = np.full(4, np.nan)
    for side in range(2):
        j = which[side]
        if j < 0:
            continue
        x1, y1, x2, y2 = segs[j, 0], segs[j, 1], segs[j, 2], segs[j, 3]
        ang = (math.atan2(y2 - y1, x2 - x1) - sth + 0.5 * math.pi) % math.pi - 0.5 * math.pi
        if ang == -0.5 * math.pi:
            ang = 0.5 * math.pi
        length = math.hypot(x2 - x1, y2 - y1)
        out[2 * side] = abs((x2 - x1) * (y1 - sy) - (y2 - y1) * (x1 - sx)) / length
        out[2 * side + 1] = ang
    return out[0], out[1], out[2], out[3]


@numba.njit(cache=True)
def sensor_pose(x, y, heading, mount):
    """World pose of a sensor mounted at (mount x, y, heading) on a body at (x, y, heading)."""
    c, s = math.cos(heading), math.sin(heading)
    return x + c * mount[0] - s * mount[1], y + s * mount[0] + c * mount[1], heading + mount[2]


@numba.njit(cache=True)
def _sense(segs, nominal, route, route_s, s_hint, x, y, af, mount, lid, cos_tab, sin_tab, seed, ranges, scaled, hit):
    """The lidar scan and the ground truth at a joint pose, in one compiled call (see World.sense)."""
    sx, sy, sth = sensor_pose(x, y, af, mount)
    amin, ainc, rmin, rmax, sigma, dust_p, drop_p = lid[0], lid[1], lid[2], lid[3], lid[4], lid[5], lid[6]
    lidar._raycast(segs, sx, sy, sth, amin, ainc, cos_tab, sin_tab, rmax, ranges, hit)
    if seed >= 0:
        lidar._noise(ranges, seed, sigma, dust_p, drop_p, rmin, rmax)
    for k in range(ranges.shape[0]):
        scaled[k] = ranges[k] / rmax
    progress, lateral, tangent, _ = project_on_route(x, y, route, route_s, s_hint, 30.0)
    ld, la, rd, ra = wall_truth(nominal, sx, sy, sth, rmax)
    return sx, sy, sth, progress, lateral, wrap_angle(af - tangent), ld, la, rd, ra


MAX_OPENINGS = 8
"""Rows of ``World.true_openings`` (fixed, so that vector envs can batch it)."""


@numba.njit(cache=True)
def mouths_in_view(mouths, sx, sy, sth, range_max, out):
    """Fill ``out`` (k, 7) with the branch mouths (rows: x, y, axis, mouth width, branch width,
    taken; world frame) whose centre lies within ``range_max`` of a sensor at (sx, sy, sth), in
    its frame and nearest first: rows of 1 (a mouth), bearing (rad), range (m), axis (rad), mouth
    width (m), branch width (m), taken (1 or 0); rows of zeros after the last (zeros, not NaN, so
    that equal infos compare equal)."""
    c, s = math.cos(sth), math.sin(sth)
    ranges = np.empty(mouths.shape[0])
    for i in range(mouths.shape[0]):
        ranges[i] = math.hypot(mouths[i, 0] - sx, mouths[i, 1] - sy)
    out[:] = 0.0
    k = 0
    for i in np.argsort(ranges):
        if ranges[i] > range_max or k >= out.shape[0]:
            break
        dx, dy = mouths[i, 0] - sx, mouths[i, 1] - sy
        out[k, 0] = 1.0
        out[k, 1] = math.atan2(-s * dx + c * dy, c * dx + s * dy)
        out[k, 2] = ranges[i]
        out[k, 3] = (mouths[i, 2] - sth + math.pi) % (2.0 * math.pi) - math.pi
        out[k, 4], out[k, 5], out[k, 6] = mouths[i, 3], mouths[i, 4], mouths[i, 5]
        k += 1
    return out


class Sensed(NamedTuple):
    """What the loader senses at one instant, with the ground truth to judge it (SI units)."""

    ranges: np.ndarray
    """The lidar scan, m."""
    scaled: np.ndarray
    """The same scan over range_max, float32 (the scan observation)."""
    sensor: tuple[float, float, float]
    """World pose of the lidar: x, y (m), heading (rad)."""
    progress: float
    """Arc length of the joint's projection on the route, m."""
    lateral_error: float
    """Signed offset of the joint from the route, left positive, m."""
    heading_error: float
    """Front-body heading minus the route's tangent, rad in [-pi, pi)."""
    true_walls: tuple[float, float, float, float]
    """Nominal walls at +-90 deg in the sensor frame: left distance, angle, right distance, angle (m, rad; NaN: none)."""


@dataclass(frozen=True, eq=False)
class Snapshot:
    """What rendering needs, copied out of the world (no pymunk objects)."""

    walls: np.ndarray
    route: np.ndarray
    front: tuple[float, float, float]
    rear: tuple[float, float, float]
    vehicle: VehicleConfig
    sensor: tuple[float, float, float]
    scan_points: np.ndarray
    edge_lines: list[np.ndarray] = field(default_factory=list)
    collision: bool = False


CLEARANCE_RANGE = 2.0  # m: walls farther than this from the bodies are not searched for clearance


class World:
    """One roadway with one loader. Pure simulation: no gymnasium, no drawing.

    pymunk integrates the loader (two bodies, pivot, steering motor, no-slip axles). The walls
    are plain segment arrays: the lidar casts against them and ``contact`` tests the bodies'
    rectangles against them exactly after every sub-step. Contact ends an episode, so no
    rebound is simulated; the loader stays where it touched.
    """

    def __init__(
        self,
        scenario: Scenario,
        vehicle: VehicleConfig,
        sensor: lidar.LidarConfig,
        physics: PhysicsConfig,
        start: tuple[float, float, float] | None = None,
    ) -> None:
        self.scenario = scenario
        self.vehicle_config = vehicle
        self.lidar_config = sensor
        self.physics = physics
        self.segments = scenario.wall_segments(rough=True)
        self.nominal_segments = scenario.wall_segments(rough=False)
        self.route = np.ascontiguousarray(scenario.route, dtype=np.float64)
        self.route_s = cumulative_length(self.route)
        self.route_length = float(self.route_s[-1])
        self._junction_s = [j.s for j in scenario.junctions]
        self._junction_cmd = [j.command for j in scenario.junctions]
        self.mouths = np.array(
            [[*m.centre, m.axis, m.width, m.branch_width, float(m.taken)] for m in scenario.mouths()], dtype=np.float64
        ).reshape(-1, 6)
        """The roadway's branch mouths, world frame: x, y (m), axis (rad), mouth width, branch width (m), taken."""
        c = sensor
        self._mount = c.mount
        self._lidar_params = np.array(
            [c.angle_min, c.angle_increment, c.range_min, c.range_max, c.range_sigma, c.dust_prob, c.dropout_prob]
        )
        self._cos, self._sin = c.direction_table
        self._hit = np.empty(c.n_beams, dtype=np.int64)
        self._sub_dt = self.physics.dt / self.physics.substeps
        self._contact_distance = 0.5 * self.physics.wall_thickness
        self._contact = ContactModel(self.segments, vehicle.boxes, CLEARANCE_RANGE)
        self.place(start or scenario.start)

    def set_lidar_noise(self, range_sigma: float, dust_prob: float, dropout_prob: float) -> None:
        """The lidar's noise from now on: Gaussian range noise (m) and the dust and dropout probabilities."""
        self._lidar_params[4:7] = range_sigma, dust_prob, dropout_prob

    def place(self, start: tuple[float, float, float]) -> None:
        """Put the loader at rest at ``start`` (joint x, y in m, heading in rad; both bodies in line)."""
        if hasattr(self, "space"):
            self.release()
        self.space = pymunk.Space()
        self.vehicle = ArticulatedVehicle(self.space, self.vehicle_config, *start, exact=self.physics.exact_placement)
        self.collided = False
        self._update_contact()
        self.speed = self.vehicle.speed  # front axle, m/s, as of the last step

    def release(self) -> None:
        """Take the loader's bodies and joints out of the physics space; call before dropping the
        world (or its space). Collected in one garbage-collection cycle with its bodies, a space
        may be freed after them, and pymunk's ``spacefree`` then reads freed memory: a segfault,
        seen in a Ray trial. The world is not stepped again until ``place``."""
        self.space.remove(*self.space.constraints, *self.space.bodies)

    def _update_contact(self) -> None:
        self.pose = self.vehicle.pose()  # joint x, y (m), front and rear heading (rad)
        x, y, af, ar = self.pose
        self._clearance = self._contact.distance(x, y, af, ar)
        # a wall segment is a slab of wall_thickness around its centre line
        self.collided = self.collided or self._clearance < self._contact_distance

    def step(self, articulation_rate: float, speed: float) -> None:
        """Advance one control period holding the commands (rad/s, m/s).

        Wall contact is tested exactly after every sub-step; the loader stops where it touched
        (contact ends an episode, so no rebound is simulated) and later steps leave it there.
        """
        if self.collided:
            return
        v = self.vehicle
        v.command(articulation_rate, speed)
        v.update_drive(self.speed)
        for _ in range(self.physics.substeps):
            v.substep(self._sub_dt, self.pose)
            self._update_contact()
            if self.collided:
                break
        self.speed = v.speed

    # ---------------------------------------------------------------- state read-outs

    def poses(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(x, y, heading) of the articulation joint with the front heading, and with the rear heading."""
        x, y, af, ar = self.pose
        return (x, y, af), (x, y, ar)

    def sensor_pose(self, front: tuple[float, float, float] | None = None) -> tuple[float, float, float]:
        """World pose of the lidar on the front body."""
        x, y, th = front or self.poses()[0]
        return sensor_pose(x, y, th, self._mount)

    def sense(self, rng: np.random.Generator | None, s_hint: float) -> Sensed:
        """The lidar scan from the current pose (noise drawn from ``rng``; None: noise-free) and the truth.

        The route projection searches within 30 m of ``s_hint`` (the last progress, m), so a
        route that passes near itself is not confused.
        """
        x, y, af, _ = self.pose
        n = self._cos.shape[0]
        ranges, scaled = np.empty(n), np.empty(n, dtype=np.float32)
        seed = -1 if rng is None else lidar.noise_seed(rng)
        sx, sy, sth, progress, lateral, herr, ld, la, rd, ra = _sense(
            self.segments, self.nominal_segments, self.route, self.route_s, s_hint, x, y, af,
            self._mount, self._lidar_params, self._cos, self._sin, seed, ranges, scaled, self._hit,
        )  # fmt: skip
        return Sensed(ranges, scaled, (sx, sy, sth), progress, lateral, herr, (ld, la, rd, ra))

    def route_state(self, x: float, y: float, heading: float, s_hint: float) -> tuple[float, float, float]:
        """(progress s along the route, lateral offset left +, heading error) of a pose, m, m, rad.

        The projection searches within 30 m of ``s_hint`` (the last progress), so a route that
        passes near itself is not confused.
        """
        s, lateral, tangent, _ = project_on_route(x, y, self.route, self.route_s, s_hint, 30.0)
        return s, lateral, wrap_angle(heading - tangent)

    def next_command(self, s: float) -> Command:
        """The command at the next junction ahead (until its centre is passed); STRAIGHT when none."""
        i = bisect.bisect_right(self._junction_s, s)
        return self._junction_cmd[i] if i < len(self._junction_cmd) else Command.STRAIGHT

    def true_openings(self, sensor: tuple[float, float, float]) -> np.ndarray:
        """The nearest ``MAX_OPENINGS`` branch mouths within lidar range, in the frame of the sensor
        at ``sensor``, zero-padded to (MAX_OPENINGS, 7) (see ``mouths_in_view``)."""
        out = np.empty((MAX_OPENINGS, 7))
        return mouths_in_view(self.mouths, sensor[0], sensor[1], sensor[2], self.lidar_config.range_max, out)

    def clearance_at(self, x: float, y: float, heading: float) -> float:
        """``clearance()`` of the loader standing in line at the joint pose (x, y, heading), m."""
        return self._contact.distance(x, y, heading, heading)

    def clearance(self) -> float:
        """Smallest distance from the loader's two rectangles to a wall's centre line, m.

        Walls farther than CLEARANCE_RANGE (2 m) are not searched: then inf. Contact is a
        clearance under half the wall thickness.
        """
        return self._clearance

    def snapshot(self, scan: np.ndarray | None = None, edge_lines: list[np.ndarray] | None = None) -> Snapshot:
        """Copy out what a renderer needs."""
        front, rear = self.poses()
        sensor = self.sensor_pose(front)
        pts = np.zeros((0, 2))
        if scan is not None:
            a = self.lidar_config.angles + sensor[2]
            ok = scan < self.lidar_config.range_max
            pts = np.column_stack([sensor[0] + scan * np.cos(a), sensor[1] + scan * np.sin(a)])[ok]
        return Snapshot(
            self.segments, self.route, front, rear, self.vehicle_config, sensor, pts, edge_lines or [], self.collided
        )
