"""The simulated world: a roadway's walls in a pymunk space, the articulated loader, its lidar."""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass, field

import numba
import numpy as np
import pymunk

from detector._options import positive

from . import lidar
from .geometry import cumulative_length, project_on_route, wrap_angle
from .roadways import Command, Scenario
from .vehicle import VEHICLE_COLLISION_TYPE, WALL_COLLISION_TYPE, ArticulatedVehicle, VehicleConfig


@dataclass(frozen=True)
class PhysicsConfig:
    """Integration rates and wall contact geometry."""

    control_hz: float = 10.0
    """Control (env step) rate, Hz."""
    substeps: int = 2
    """Physics sub-steps per control step."""
    wall_thickness: float = 0.2
    """Collision thickness of the wall segments, m (pymunk segment radius = half)."""

    def __post_init__(self) -> None:
        positive(self, "control_hz", "wall_thickness")
        if not isinstance(self.substeps, int) or isinstance(self.substeps, bool) or not 1 <= self.substeps <= 100:
            raise ValueError(f"PhysicsConfig.substeps must be an integer in [1, 100], got {self.substeps!r}")

    @property
    def dt(self) -> float:
        """Control period, s."""
        return 1.0 / self.control_hz


@numba.njit(cache=True)
def _wall_truth(segs, sx, sy, sth, range_max):
    # two beams, at -90 deg (right) and +90 deg (left)
    cos_t = np.zeros(2)
    sin_t = np.array([-1.0, 1.0])
    ranges = np.empty(2)
    hit = np.empty(2, dtype=np.int64)
    out = np.full(4, np.nan)
    lidar._raycast(segs, sx, sy, sth, -0.5 * math.pi, math.pi, cos_t, sin_t, range_max, ranges, hit)
    for side in range(2):  # left first
        j = hit[1 - side]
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
STREAM_RADIUS = 11.0  # m: wall segments this close to the joint are in the physics space (body: 6.6 m)
STREAM_EVERY = 2.0  # m: re-select them after the loader has moved this far


def _outline(v: VehicleConfig, spacing: float = 1.0) -> np.ndarray:
    """Points on both bodies' outlines in body frames: (n, 3) of x, y, 0 front / 1 rear."""
    pts = []
    h = v.width / 2.0
    for body, x0, x1 in ((0, 0.0, v.front_overhang), (1, -v.rear_overhang, 0.0)):
        corners = [(x0, -h), (x1, -h), (x1, h), (x0, h), (x0, -h)]
        for (ax, ay), (bx, by) in itertools.pairwise(corners):
            n = max(1, math.ceil(math.hypot(bx - ax, by - ay) / spacing))
            for k in range(n):
                pts.append((ax + (bx - ax) * k / n, ay + (by - ay) * k / n, body))
    return np.array(pts)


@numba.njit(cache=True)
def _clearance(outline, bodies, segs, x, y, af, ar):
    """Smallest distance from the outline points to segments given as (x1, y1, ex, ey, 1/|e|^2).

    ``bodies`` holds per body (front, rear) its centre x in the body frame and a search radius:
    only segments within it of the body's centre are tried against that body's points.
    """
    best = np.inf
    near = np.empty(segs.shape[0], dtype=np.int64)
    for body in range(2):
        th = af if body == 0 else ar
        c, s = math.cos(th), math.sin(th)
        cx, cy = x + c * bodies[body, 0], y + s * bodies[body, 0]
        r2 = bodies[body, 1] ** 2
        m = 0
        for j in range(segs.shape[0]):
            ax, ay, ex, ey = segs[j, 0], segs[j, 1], segs[j, 2], segs[j, 3]
            t = min(1.0, max(0.0, ((cx - ax) * ex + (cy - ay) * ey) * segs[j, 4]))
            dx, dy = cx - ax - t * ex, cy - ay - t * ey
            if dx * dx + dy * dy < r2:
                near[m] = j
                m += 1
        for i in range(outline.shape[0]):
            if outline[i, 2] != body:
                continue
            lx, ly = outline[i, 0], outline[i, 1]
            px, py = x + c * lx - s * ly, y + s * lx + c * ly
            for q in range(m):
                j = near[q]
                ax, ay, ex, ey = segs[j, 0], segs[j, 1], segs[j, 2], segs[j, 3]
                t = min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) * segs[j, 4]))
                dx, dy = px - ax - t * ex, py - ay - t * ey
                best = min(best, dx * dx + dy * dy)
    return math.sqrt(best)


class World:
    """One roadway with one loader. Pure simulation: no gymnasium, no drawing."""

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
        self._build(start or scenario.start)

    def _build(self, start: tuple[float, float, float]) -> None:
        self.space = space = pymunk.Space()
        self.collided = False
        space.on_collision(VEHICLE_COLLISION_TYPE, WALL_COLLISION_TYPE, begin=self._on_contact)
        self.vehicle = ArticulatedVehicle(space, self.vehicle_config, *start)
        self._sub_dt = self.physics.dt / self.physics.substeps
        segs = self.segments
        self._mid = 0.5 * (segs[:, 0:2] + segs[:, 2:4])
        self._half = 0.5 * np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
        self._shapes: dict[int, pymunk.Segment] = {}
        self._active: set[int] = set()
        self._streamed_at = (math.inf, math.inf)
        self._outline = _outline(self.vehicle_config)
        v = self.vehicle_config
        # per body: centre (body frame x) and search radius = half diagonal + CLEARANCE_RANGE
        self._bodies = np.array(
            [
                [0.5 * v.front_overhang, 0.5 * math.hypot(v.front_overhang, v.width) + CLEARANCE_RANGE],
                [-0.5 * v.rear_overhang, 0.5 * math.hypot(v.rear_overhang, v.width) + CLEARANCE_RANGE],
            ]
        )
        self._stream_walls(start[0], start[1])

    def _stream_walls(self, x: float, y: float) -> None:
        """Keep the wall segments within STREAM_RADIUS of the loader in the pymunk space.

        Creating a pymunk shape costs ~15 us in Python, so a roadway's thousand segments are added
        lazily as the loader approaches them instead of all at reset; far ones are removed.
        """
        if math.hypot(x - self._streamed_at[0], y - self._streamed_at[1]) < STREAM_EVERY:
            return
        self._streamed_at = (x, y)
        near = np.hypot(self._mid[:, 0] - x, self._mid[:, 1] - y) < STREAM_RADIUS + self._half
        want = set(np.flatnonzero(near).tolist())
        radius = self.physics.wall_thickness / 2.0
        for i in want - self._active:
            shape = self._shapes.get(i)
            if shape is None:
                x1, y1, x2, y2 = self.segments[i]
                shape = self._shapes[i] = pymunk.Segment(self.space.static_body, (x1, y1), (x2, y2), radius)
                shape.collision_type = WALL_COLLISION_TYPE
            self.space.add(shape)
        for i in self._active - want:
            self.space.remove(self._shapes[i])
        self._active = want
        segs = self.segments[sorted(want)] if want else np.zeros((0, 4))
        ex, ey = segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]
        # x1, y1, ex, ey, 1/|e|^2: the clearance loop then needs no division
        self._active_segs = np.ascontiguousarray(
            np.column_stack([segs[:, 0], segs[:, 1], ex, ey, 1.0 / (ex * ex + ey * ey)])
        )

    def _on_contact(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        self.collided = True

    def step(self, articulation_rate: float, speed: float) -> None:
        """Advance one control period holding the commands (rad/s, m/s)."""
        v = self.vehicle
        v.command(articulation_rate, speed)
        v.update_drive()
        for _ in range(self.physics.substeps):
            v.before_substep(self._sub_dt)
            self.space.step(self._sub_dt)
        x, y, _, _ = v.pose()
        self._stream_walls(x, y)

    # ---------------------------------------------------------------- state read-outs

    def poses(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(x, y, heading) of the articulation joint with the front heading, and with the rear heading."""
        x, y, af, ar = self.vehicle.pose()
        return (x, y, af), (x, y, ar)

    def sensor_pose(self, front: tuple[float, float, float] | None = None) -> tuple[float, float, float]:
        """World pose of the lidar on the front body."""
        x, y, th = front or self.poses()[0]
        c, s = math.cos(th), math.sin(th)
        cfg = self.lidar_config
        return (
            x + c * cfg.mount_x - s * cfg.mount_y,
            y + s * cfg.mount_x + c * cfg.mount_y,
            th + math.radians(cfg.mount_heading_deg),
        )

    def scan(self, rng: np.random.Generator | None, sensor: tuple[float, float, float] | None = None) -> np.ndarray:
        """A lidar scan (ranges, m) from the current pose; ``rng`` draws its noise (None: noise-free)."""
        return lidar.scan(self.segments, sensor or self.sensor_pose(), self.lidar_config, rng)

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

    def true_walls(self, sensor: tuple[float, float, float]) -> tuple[float, float, float, float]:
        """The nominal walls struck by the beams at +-90 deg from the sensor, in the sensor frame.

        Returns (left distance, left angle, right distance, right angle): perpendicular distance
        to the struck segment's line (m) and its direction (rad, in (-pi/2, pi/2]); NaN if none.
        """
        return _wall_truth(self.nominal_segments, sensor[0], sensor[1], sensor[2], self.lidar_config.range_max)

    def clearance(self) -> float:
        """Smallest distance from the loader's outline (sampled every 1 m) to a wall, m.

        Walls farther than CLEARANCE_RANGE (2 m) from the bodies are not searched: then inf.
        """
        x, y, af, ar = self.vehicle.pose()
        return _clearance(self._outline, self._bodies, self._active_segs, x, y, af, ar)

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
