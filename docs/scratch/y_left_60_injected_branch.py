"""How early, and how exactly, must the PID know the 60 deg Y's branch to take it?

    python docs/scratch/y_left_60_injected_branch.py X0 [AXIS_DEG] [CENTRE_X]

From the first step at which the sensor lies ``X0`` m or more along the drift of
``scenarios/y_left_60_narrow.yaml``, the PID's junction plan is handed the branch as a sighting
with its walls in view: axis ``AXIS_DEG`` (60, the true one) and a centre line through
(``CENTRE_X``, 0) on the drift's centre line (40 m, the true crossing), in the plan's frame.
Before, it sees what the env's openings give. Prints how many of seeds 100-109 reach the goal.

It reads the world's pose to place the injected branch on purpose: an experiment, not an
interface.
"""

from __future__ import annotations

import math
import sys

import gymnasium as gym
import numpy as np

import mine_nav_env
from agents.pid import PIDFollower, Sighting


def main() -> None:
    x_from = float(sys.argv[1])
    axis = math.radians(float(sys.argv[2]) if len(sys.argv) > 2 else 60.0)
    centre_x = float(sys.argv[3]) if len(sys.argv) > 3 else 40.0
    env = gym.make(mine_nav_env.ENV_ID, scenario="scenarios/y_left_60_narrow.yaml")
    pid = PIDFollower.for_env(env)
    world = lambda: env.unwrapped._world  # noqa: E731 (a new world at every reset)
    anchor: list[tuple[float, float, float] | None] = [None]  # the front axle's pose when the plan was laid
    observed = pid._sighting

    def injected(o: np.ndarray) -> Sighting | None:
        if world().sensor_pose()[0] < x_from or pid.plan is None or anchor[0] is None:
            return observed(o)
        x0, y0, th0 = anchor[0]
        c, s = math.cos(th0), math.sin(th0)

        def to_plan(p: tuple[float, float]) -> np.ndarray:
            return np.array([c * (p[0] - x0) + s * (p[1] - y0), -s * (p[0] - x0) + c * (p[1] - y0)])

        line = to_plan((centre_x + 2.0 * math.cos(axis), 2.0 * math.sin(axis)))
        return Sighting(to_plan((44.0, 2.4)), 9.0, axis - th0, True, line)

    pid._sighting = injected
    reached = 0
    for seed in range(100, 110):
        obs, info = env.reset(seed=seed)
        pid.reset()
        anchor[0] = None
        while True:
            had_plan = pid.plan is not None
            action = pid.act(obs)
            if pid.plan is not None and not had_plan:
                (x, y, th), _ = world().poses()
                anchor[0] = (x + pid.l1 * math.cos(th), y + pid.l1 * math.sin(th), th)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        reached += bool(info["success"])
    print(f"injected from {x_from} m (axis {math.degrees(axis):.0f} deg, centre line at {centre_x} m): {reached}/10")


if __name__ == "__main__":
    main()
