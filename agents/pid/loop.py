"""The follower's loops: the PID on a lateral error, the speed law, and pure pursuit to a point."""

from __future__ import annotations

import math

from mine_nav_env import VehicleConfig

from .gains import LoopGains, SpeedGains


class WallLoop:
    """A PID on a look-ahead lateral error (m, left +) sets the desired articulation; a
    proportional loop turns the articulation error into the articulation-rate action. It carries
    the integral and the filtered derivative from step to step (``reset`` clears them)."""

    def __init__(self, loop: LoopGains, speed: SpeedGains, dt: float, max_speed: float) -> None:
        self.gains, self.speed_gains, self.dt, self.max_speed = loop, speed, dt, max_speed
        self.reset()

    def reset(self) -> None:
        """Clear the integral and derivative memory."""
        self.integral = 0.0
        self.derivative = 0.0
        self.last_error: float | None = None

    def step(self, error: float, articulation: float, heading_error: float, edges_seen: bool) -> tuple[float, float]:
        """(articulation-rate action, speed action) for a lateral error (m) at an articulation (rad)."""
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
        s = self.speed_gains
        slow = not edges_seen or abs(heading_error) > s.slow_heading or abs(articulation) > s.slow_articulation
        return steer, self.speed_action(s.slow if slow else s.cruise)

    def speed_action(self, speed: float) -> float:
        """The speed action for a speed, m/s."""
        return 2.0 * speed / self.max_speed - 1.0


def pursuit_steer(
    axle: tuple[float, float, float],
    target: tuple[float, float],
    articulation: float,
    vehicle: VehicleConfig,
    gains: LoopGains,
) -> float:
    """Pure pursuit from the front axle (x, y, heading) to a target point: the articulation-rate action."""
    x, y, th = axle
    c, s = math.cos(th), math.sin(th)
    dx, dy = target[0] - x, target[1] - y
    fx, fy = c * dx + s * dy, -s * dx + c * dy
    curvature = 2.0 * fy / max(fx * fx + fy * fy, 1e-6)
    limit = gains.max_articulation
    goal = max(-limit, min(limit, vehicle.articulation_for_curvature(curvature)))
    return max(-1.0, min(1.0, gains.k_articulation * (goal - articulation)))
