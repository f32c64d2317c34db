"""The blind turn along a wall and the collision shield: the follower's parts that read the raw scan."""

from __future__ import annotations

import math

import numpy as np

from mine_nav_env import EDGE_BRANCH_LAYOUT as E
from mine_nav_env import LidarConfig, VehicleConfig

from .gains import BlindTurnGains, ShieldGains
from .loop import WallLoop

CONTOUR_CONE = math.radians(5.0)
"""``BlindTurn.CONTOUR`` reads the returns more than this off dead ahead and astern, rad."""
SHIELD_RATES = np.linspace(-1.0, 1.0, 9)
"""The articulation-rate actions the shield chooses among."""


class Beams:
    """The lidar's beams as the follower reads them: bearings (rad) and their cosines and sines."""

    def __init__(self, lidar: LidarConfig) -> None:
        self.angles = np.asarray(lidar.angles, dtype=np.float64)
        self.cos, self.sin = np.cos(self.angles), np.sin(self.angles)
        self.range_max = lidar.range_max

    def __len__(self) -> int:
        return self.angles.shape[0]


class ContourSteering:
    """``BlindTurn.CONTOUR``: the wall loop on the distance from a probe ahead to the turn's side wall.

    The probe lies ``probe`` m ahead of the sensor; its distance to the nearest return on that
    side (beams more than ``CONTOUR_CONE`` off dead ahead and astern) is held at ``clearance``.
    Where the wall bends away into a branch, the distance grows and the loader bends after it,
    whatever the branch's angle or its corner's rounding.
    """

    def __init__(self, gains: BlindTurnGains, beams: Beams, loop: WallLoop, slow_action: float) -> None:
        self.gains, self.beams, self.loop, self.slow_action = gains, beams, loop, slow_action

    def steer(self, ranges: np.ndarray, side: float, articulation: float, planned: np.ndarray) -> np.ndarray:
        """The action along the wall on ``side`` (1 left, -1 right) of a scan (m), at an
        articulation (rad); with no return on that side, ``planned`` stands."""
        b = self.beams
        wall = (
            (ranges < 0.999 * b.range_max)
            & (side * b.angles > CONTOUR_CONE)
            & (np.abs(b.angles) < math.pi - CONTOUR_CONE)
        )
        if not wall.any():
            return planned
        r = ranges[wall]
        distance = float(np.min(np.hypot(r * b.cos[wall] - self.gains.probe, r * b.sin[wall])))
        steer, _ = self.loop.step(side * (distance - self.gains.clearance), articulation, 0.0, True)
        return np.array([steer, self.slow_action], dtype=np.float32)


class CollisionShield:
    """The steering nearest the chosen one whose rollout keeps both bodies ``margin`` m from every
    return (``ShieldGains``); the chosen one itself when none does.

    The rollout drives the articulated kinematics for ``horizon`` s in 0.2 s steps at a steady
    articulation rate (held at the joint's limit), from the front axle's pose now; the returns are
    where the scan saw them, so only walls in view are kept clear.
    """

    def __init__(self, gains: ShieldGains, beams: Beams, vehicle: VehicleConfig, sensor_ahead: float) -> None:
        self.gains, self.beams, self.vehicle = gains, beams, vehicle
        self.l1 = vehicle.front_axle_to_joint
        self.offset = sensor_ahead - self.l1  # the sensor ahead of the front axle, m

    def check(self, o: np.ndarray, ranges: np.ndarray, action: np.ndarray) -> np.ndarray:
        """``action`` for an ``edges`` observation ``o`` and its scan (m), or the nearest clear one."""
        b, v, g = self.beams, self.vehicle, self.gains
        hit = ranges < 0.999 * b.range_max
        if not hit.any():
            return action
        px, py = self.offset + ranges[hit] * b.cos[hit], ranges[hit] * b.sin[hit]
        commanded = 0.5 * (float(action[1]) + 1.0) * v.max_speed
        speed = max(max(o[E.speed], 0.0) * v.max_speed, 0.5 * commanded)
        ahead, behind = v.front_overhang, v.rear_overhang
        half, margin = 0.5 * v.width + g.margin, g.margin
        dt = 0.2
        steps = round(g.horizon / dt)
        start = o[E.articulation] * v.max_articulation
        l1 = self.l1
        max_rate, limit = v.max_articulation_rate, v.max_articulation

        def clear(u: float) -> bool:
            x = y = th = 0.0
            gamma = start
            for _ in range(steps):
                rate = u * max_rate
                if abs(gamma + rate * dt) >= limit:
                    rate = 0.0
                th_dot = v.heading_rate(speed, gamma, rate)
                x, y = x + speed * dt * math.cos(th), y + speed * dt * math.sin(th)
                th, gamma = th + th_dot * dt, gamma + rate * dt
                dx, dy = px - (x - l1 * math.cos(th)), py - (y - l1 * math.sin(th))  # from the joint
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
