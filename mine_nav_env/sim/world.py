"""The simulated world: a roadway's walls in a pymunk space, the articulated loader, its lidar."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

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


@dataclass(frozen=True)
class WallTruth:
    """The true wall beside the sensor, in the sensor frame (for judging a detector)."""

    distance: float
    """Perpendicular distance from the sensor to the wall line, m (nan: no wall in range)."""
    angle: float
    """Wall direction in the sensor frame, rad in (-pi/2, pi/2] (nan: none)."""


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
        self._junction_s = np.array([j.s for j in scenario.junctions])
        self._junction_cmd = [j.command for j in scenario.junctions]
        self._build(start or scenario.start)

    def _build(self, start: tuple[float, float, float]) -> None:
        self.space = space = pymunk.Space()
        radius = self.physics.wall_thickness / 2.0
        for x1, y1, x2, y2 in self.segments:
            seg = pymunk.Segment(space.static_body, (x1, y1), (x2, y2), radius)
            seg.collision_type = WALL_COLLISION_TYPE
            space.add(seg)
        self.collided = False
        space.on_collision(VEHICLE_COLLISION_TYPE, WALL_COLLISION_TYPE, begin=self._on_contact)
        self.vehicle = ArticulatedVehicle(space, self.vehicle_config, *start)
        self._sub_dt = self.physics.dt / self.physics.substeps

    def _on_contact(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        self.collided = True

    # pickling: pymunk callbacks hold bound methods, so rebuild the space from the state
    def __getstate__(self) -> dict:
        state = {k: v for k, v in self.__dict__.items() if k not in ("space", "vehicle")}
        state["_vehicle_state"] = self.vehicle.state()
        return state

    def __setstate__(self, state: dict) -> None:
        vehicle_state = state.pop("_vehicle_state")
        collided = state["collided"]
        self.__dict__.update(state)
        self._build((0.0, 0.0, 0.0))
        self.vehicle.set_state(vehicle_state)
        self.collided = collided

    def step(self, articulation_rate: float, speed: float) -> None:
        """Advance one control period holding the commands (rad/s, m/s)."""
        v = self.vehicle
        v.command(articulation_rate, speed)
        v.update_drive()
        for _ in range(self.physics.substeps):
            v.before_substep()
            self.space.step(self._sub_dt)

    # ---------------------------------------------------------------- state read-outs

    def poses(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(x, y, heading) of the articulation joint with the front heading, and with the rear heading."""
        x, y = self.vehicle.front.position
        return (x, y, self.vehicle.front.angle), (x, y, self.vehicle.rear.angle)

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
        ahead = np.nonzero(self._junction_s > s)[0]
        return self._junction_cmd[ahead[0]] if len(ahead) else Command.STRAIGHT

    def true_walls(self, sensor: tuple[float, float, float]) -> tuple[WallTruth, WallTruth]:
        """The nominal walls struck by the beams at +-90 deg from the sensor, as (left, right) lines."""
        out = []
        cos_t, sin_t = np.array([0.0, 0.0]), np.array([-1.0, 1.0])
        ranges = np.empty(2)
        hit = np.empty(2, dtype=np.int64)
        lidar._raycast(
            self.nominal_segments, *sensor, -math.pi / 2, math.pi, cos_t, sin_t, self.lidar_config.range_max, ranges, hit
        )
        for k in (1, 0):  # left (+90 deg) first
            if hit[k] < 0:
                out.append(WallTruth(math.nan, math.nan))
                continue
            x1, y1, x2, y2 = self.nominal_segments[hit[k]]
            ang = wrap_angle(math.atan2(y2 - y1, x2 - x1) - sensor[2])
            if ang <= -math.pi / 2:
                ang += math.pi
            elif ang > math.pi / 2:
                ang -= math.pi
            length = math.hypot(x2 - x1, y2 - y1)
            dist = abs((x2 - x1) * (y1 - sensor[1]) - (y2 - y1) * (x1 - sensor[0])) / length
            out.append(WallTruth(dist, ang))
        return out[0], out[1]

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
