"""The centre-articulated loader (LHD) as two pymunk bodies joined at the articulation pivot.

Both bodies have their local origin at the articulation joint, x forward. Steering is a
rate-limited ``SimpleMotor`` on the joint with a ``RotaryLimitJoint`` for the +-limit; each axle
is held against lateral slip by a ``GrooveJoint`` to a kinematic rail that is re-laid under the
axle, along its body, before every sub-step (the rail does not move, so the groove forbids lateral
axle velocity up to the tyres' friction limit). Drive and brake are longitudinal forces at the axles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from mine_nav_common.options import positive

from . import chipmunk
from .chipmunk import lib as _cp
from .geometry import clamp

GRAVITY = 9.81  # m/s^2


@dataclass(frozen=True)
class VehicleConfig:
    """Geometry and drive of a 10-14 t class articulated loader (defaults)."""

    front_axle_to_joint: float = 1.8
    """L1: front axle ahead of the articulation joint, m."""
    rear_axle_to_joint: float = 1.9
    """L2: rear axle behind the articulation joint, m."""
    front_overhang: float = 4.6
    """Joint to the front end (bucket lip), m."""
    rear_overhang: float = 5.9
    """Joint to the rear end, m (total length = front_overhang + rear_overhang)."""
    width: float = 2.7
    """Body width, m."""
    front_mass: float = 5500.0
    """Front body mass, kg."""
    rear_mass: float = 6500.0
    """Rear body mass, kg."""
    max_speed: float = 4.0
    """Top speed (front axle), m/s."""
    max_drive_accel: float = 1.0
    """Drive force limit divided by total mass, m/s^2."""
    max_brake_decel: float = 3.0
    """Brake force limit divided by total mass, m/s^2."""
    speed_gain: float = 2.0
    """Speed controller: force = gain * mass * (v_cmd - v), 1/s."""
    max_articulation_deg: float = 42.0
    """Articulation limit, +- deg."""
    max_articulation_rate_deg: float = 15.0
    """Articulation rate limit, deg/s."""
    articulation_torque: float = 4.0e5
    """Steering cylinder torque limit on the joint, N m."""
    lateral_friction: float = 0.9
    """Tyre friction coefficient limiting the lateral axle force (mu * g * axle load); inf = ideal."""

    def __post_init__(self) -> None:
        positive(
            self,
            "front_axle_to_joint",
            "rear_axle_to_joint",
            "front_overhang",
            "rear_overhang",
            "width",
            "front_mass",
            "rear_mass",
            "max_speed",
            "max_drive_accel",
            "max_brake_decel",
            "speed_gain",
            "max_articulation_deg",
            "max_articulation_rate_deg",
            "articulation_torque",
        )
        if not (self.lateral_friction > 0):
            raise ValueError(f"VehicleConfig.lateral_friction must be > 0 (inf allowed), got {self.lateral_friction!r}")
        if self.max_articulation_deg >= 80:
            raise ValueError(f"VehicleConfig.max_articulation_deg must be < 80, got {self.max_articulation_deg}")
        if self.front_axle_to_joint >= self.front_overhang or self.rear_axle_to_joint >= self.rear_overhang:
            raise ValueError("VehicleConfig: the axles must lie within the body (axle distance < overhang)")

    @property
    def length(self) -> float:
        """Overall length, m."""
        return self.front_overhang + self.rear_overhang

    @property
    def boxes(self) -> np.ndarray:
        """Per body (front, rear): its rectangle's x0, x1 and half width in its frame (origin at the joint), m."""
        h = self.width / 2.0
        return np.array([[0.0, self.front_overhang, h], [-self.rear_overhang, 0.0, h]])

    @property
    def max_articulation(self) -> float:
        """Articulation limit, rad."""
        return math.radians(self.max_articulation_deg)

    @property
    def max_articulation_rate(self) -> float:
        """Articulation rate limit, rad/s."""
        return math.radians(self.max_articulation_rate_deg)

    def turning_radius(self, articulation: float) -> float:
        """Steady-state radius of the front axle's circle at a held articulation angle (rad), m."""
        l1, l2 = self.front_axle_to_joint, self.rear_axle_to_joint
        return (l1 * math.cos(articulation) + l2) / abs(math.sin(articulation))

    def articulation_for_curvature(self, curvature: float) -> float:
        """The articulation angle whose steady front-axle circle has this curvature (1/m, left +), rad.

        Solves curvature * (L1 cos g + L2) = sin g, i.e. sin(g - phi) = curvature * L2 / r with
        tan phi = curvature * L1 and r = hypot(1, curvature * L1).
        """
        l1, l2 = self.front_axle_to_joint, self.rear_axle_to_joint
        r = math.hypot(1.0, curvature * l1)
        return math.atan2(curvature * l1, 1.0) + math.asin(max(-1.0, min(1.0, curvature * l2 / r)))

    def heading_rate(self, speed: float, articulation: float, articulation_rate: float) -> float:
        """Front-body heading rate from the no-slip kinematics, rad/s (speed at the front axle)."""
        l1, l2 = self.front_axle_to_joint, self.rear_axle_to_joint
        g = articulation
        return (speed * math.sin(g) + l2 * articulation_rate) / (l1 * math.cos(g) + l2)


def body_corners(pose: tuple[float, float, float], box: np.ndarray) -> np.ndarray:
    """The (4, 2) corners (m) of a body's rectangle ``box`` (x0, x1, half width; a row of
    ``VehicleConfig.boxes``) with its frame at ``pose`` (x, y in m, heading in rad)."""
    x, y, th = pose
    x0, x1, h = box
    c, s = math.cos(th), math.sin(th)
    local = np.array([[x0, -h], [x1, -h], [x1, h], [x0, h]])
    return np.column_stack([x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1]])


def _box_body(space: pymunk.Space, mass: float, x0: float, x1: float, width: float) -> pymunk.Body:
    """A uniform rectangular body spanning x0..x1 (m) in its frame; wall contact is ``contact``'s job."""
    length = x1 - x0
    body = pymunk.Body(mass, mass * (length**2 + width**2) / 12.0)
    body.center_of_gravity = ((x0 + x1) / 2.0, 0.0)
    space.add(body)
    return body


class ArticulatedVehicle:
    """An articulated loader living in a pymunk space; commands are held between sub-steps."""

    def __init__(
        self, space: pymunk.Space, config: VehicleConfig, x: float, y: float, heading: float, exact: bool = True
    ) -> None:
        """Both bodies in line with the joint at (x, y), m, heading ``heading``, rad. ``exact=False``
        keeps ``MineNav-v0``'s placement (``PhysicsConfig.exact_placement``)."""
        self.config = c = config
        self.front = _box_body(space, c.front_mass, 0.0, c.front_overhang, c.width)
        self.rear = _box_body(space, c.rear_mass, -c.rear_overhang, 0.0, c.width)
        for body in (self.front, self.rear):
            if exact:  # Chipmunk turns a body about its centre of mass: the angle first, then the origin
                body.angle = heading
                body.position = (x, y)
            else:
                body.position = (x, y)
                body.angle = heading
        self._l1, self._l2 = c.front_axle_to_joint, c.rear_axle_to_joint
        self._mass = c.front_mass + c.rear_mass
        self.steer = pymunk.SimpleMotor(self.front, self.rear, 0.0)  # front.w - rear.w = rate
        self.steer.max_force = c.articulation_torque
        limit = pymunk.RotaryLimitJoint(self.rear, self.front, -c.max_articulation, c.max_articulation)
        pivot = pymunk.PivotJoint(self.front, self.rear, (0.0, 0.0), (0.0, 0.0))
        pivot.collide_bodies = False
        space.add(self.steer, limit, pivot)
        self._rails = []
        # The friction limit takes each body's weight as its axle's load.
        for body, anchor, load in (
            (self.front, (self._l1, 0.0), c.front_mass),
            (self.rear, (-self._l2, 0.0), c.rear_mass),
        ):
            rail = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            groove = pymunk.GrooveJoint(rail, body, (-1.0, 0.0), (1.0, 0.0), anchor)
            groove.max_force = c.lateral_friction * GRAVITY * load
            groove.collide_bodies = False
            space.add(rail, groove)
            self._rails.append(rail)
        self.speed_command = 0.0
        self.articulation_rate_command = 0.0
        self._drive = (0.0, 0.0)  # force on each axle along its body, N
        self._max_rate = c.max_articulation_rate
        self._front_axle, self._rear_axle = (self._l1, 0.0), (-self._l2, 0.0)
        # Hot path: the per-sub-step code calls the Chipmunk functions that pymunk's public
        # accessors wrap, through the ``chipmunk`` adapter (the accessors' Vec2d and checks cost more).
        self._bind()
        self._lay_rails()

    def _bind(self) -> None:
        self._hf, self._hr = chipmunk.body(self.front), chipmunk.body(self.rear)
        self._hrails = [chipmunk.body(rail) for rail in self._rails]
        self._hsteer = chipmunk.constraint(self.steer)
        self._hspace = chipmunk.space(self.front.space)

    # pickling (pymunk pickles the bodies and constraints; the raw chipmunk handles are re-bound)
    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in ("_hf", "_hr", "_hrails", "_hsteer", "_hspace")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind()

    def command(self, articulation_rate: float, speed: float) -> None:
        """Hold an articulation-rate (rad/s) and speed (m/s) command, clipped to the limits."""
        self.articulation_rate_command = clamp(articulation_rate, -self._max_rate, self._max_rate)
        self.speed_command = clamp(speed, 0.0, self.config.max_speed)
        _cp.cpSimpleMotorSetRate(self._hsteer, self.articulation_rate_command)

    def _lay_rails(self, dt: float = 0.0, pose: tuple[float, float, float, float] | None = None) -> None:
        """Lay each rail under its axle, along the body's heading at the middle of the coming step.

        Using the mid-step heading (angle + omega dt / 2) makes the no-slip constraint second-order
        accurate in dt; the current heading alone lags the turn by half a step.
        """
        x, y, af, ar = pose or self.pose()
        rail_f, rail_r = self._hrails
        _cp.cpBodySetPosition(rail_f, (x + self._l1 * math.cos(af), y + self._l1 * math.sin(af)))
        _cp.cpBodySetAngle(rail_f, af + 0.5 * dt * _cp.cpBodyGetAngularVelocity(self._hf))
        _cp.cpBodySetPosition(rail_r, (x - self._l2 * math.cos(ar), y - self._l2 * math.sin(ar)))
        _cp.cpBodySetAngle(rail_r, ar + 0.5 * dt * _cp.cpBodyGetAngularVelocity(self._hr))

    def update_drive(self, speed: float | None = None) -> None:
        """Set the drive/brake force from the speed error; held until the next call (one control step).

        ``speed`` is the current ``speed`` if the caller has it at hand.
        """
        c = self.config
        v = self.speed if speed is None else speed
        force = c.speed_gain * self._mass * (self.speed_command - v)
        self._drive = (0.5 * clamp(force, -c.max_brake_decel * self._mass, c.max_drive_accel * self._mass), 0.0)

    def before_substep(self, dt: float, pose: tuple[float, float, float, float] | None = None) -> None:
        """Re-lay the no-slip rails for a sub-step of ``dt`` s and apply the held drive force.

        ``pose`` is the current ``pose()`` if the caller has it at hand.
        """
        self._lay_rails(dt, pose)
        _cp.cpBodyApplyForceAtLocalPoint(self._hf, self._drive, self._front_axle)
        _cp.cpBodyApplyForceAtLocalPoint(self._hr, self._drive, self._rear_axle)

    def substep(self, dt: float, pose: tuple[float, float, float, float] | None = None) -> None:
        """``before_substep`` then one step of the space (the space holds no shapes or callbacks,
        so chipmunk is stepped directly, without pymunk's bookkeeping)."""
        self.before_substep(dt, pose)
        _cp.cpSpaceStep(self._hspace, dt)

    @property
    def speed(self) -> float:
        """Signed longitudinal speed of the front axle, m/s."""
        v = _cp.cpBodyGetVelocityAtLocalPoint(self._hf, (self._l1, 0.0))
        a = _cp.cpBodyGetAngle(self._hf)
        return v.x * math.cos(a) + v.y * math.sin(a)

    @property
    def articulation(self) -> float:
        """Articulation angle gamma = front heading - rear heading, rad."""
        return _cp.cpBodyGetAngle(self._hf) - _cp.cpBodyGetAngle(self._hr)

    def pose(self) -> tuple[float, float, float, float]:
        """(x, y) of the articulation joint, front heading, rear heading (m, m, rad, rad)."""
        p = _cp.cpBodyGetPosition(self._hf)
        return p.x, p.y, _cp.cpBodyGetAngle(self._hf), _cp.cpBodyGetAngle(self._hr)
