"""The ground-truth oracle: pure pursuit of the true route, the reference every controller is judged by."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mine_nav_env.sim.geometry import cumulative_length

from .pid import PIDGains, pursuit_steer, require_rate_steering


class OracleFollower:
    """Reference controller on ground truth: pure pursuit of the true route from the front axle.

    Reads the env's public ``scenario`` (the route) and ``info`` (pose, progress, articulation);
    the speed law and the articulation loop are the PID follower's. The pursuit origin is the
    front axle, the point that moves along the front body's heading, and the desired
    articulation inverts the articulated kinematics (``VehicleConfig.articulation_for_curvature``).
    """

    def __init__(self, env: Any, gains: PIDGains | None = None, look_ahead: float = 5.0) -> None:
        cfg = env.unwrapped.config
        require_rate_steering(cfg, "the oracle")
        self.env, self.gains, self.look_ahead = env, gains or PIDGains(), look_ahead
        self.vehicle = cfg.vehicle
        self.max_speed = cfg.vehicle.max_speed
        self.l1 = cfg.vehicle.front_axle_to_joint

    @classmethod
    def for_env(cls, env: Any, gains: PIDGains | None = None) -> OracleFollower:
        return cls(env, gains)

    def reset(self) -> None:
        route = self.env.unwrapped.scenario.route
        self._route = route
        self._s = cumulative_length(route)

    def act_info(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        g = self.gains
        x, y, th = info["pose"]
        c, sn = math.cos(th), math.sin(th)
        ax, ay = x + self.l1 * c, y + self.l1 * sn
        s = min(float(info["progress"]) + self.l1 + self.look_ahead, self._s[-1])
        tx, ty = np.interp(s, self._s, self._route[:, 0]), np.interp(s, self._s, self._route[:, 1])
        articulation = float(info["articulation"])
        steer = pursuit_steer((ax, ay, th), (tx, ty), articulation, self.vehicle, g.loop)
        sp = g.speed
        slow = abs(float(info["heading_error"])) > sp.slow_heading or abs(articulation) > sp.slow_articulation
        speed = sp.slow if slow else sp.cruise
        return np.array([steer, 2.0 * speed / self.max_speed - 1.0], dtype=np.float32)
