"""The PID on the commanded opening of one scan (``scan``) or of an ``OpeningTracker`` wrapped
around the env's finder, fed the sensor's exact motion (``tracked``), per episode.

    python docs/scratch/pid_tracked_openings.py FAMILY SEED EPISODES {scan,tracked} [ENV_KWARGS_JSON]

It replaces the env's finder and reads the world's sensor pose on purpose: an experiment, not an
interface (the env's observations are one scan's).
"""

from __future__ import annotations

import json
import math
import sys

import gymnasium as gym
import numpy as np

import mine_nav_env
import mine_nav_env.env as env_module
from agents.pid import PIDFollower
from detector import OpeningTracker, find_openings


def main() -> None:
    family, first, episodes, mode = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    env_kwargs = json.loads(sys.argv[5]) if len(sys.argv) > 5 else {}
    tracker, motion = OpeningTracker(), [(0.0, 0.0, 0.0)]
    if mode == "tracked":
        env_module.find_openings = lambda result, config=None: tracker.update(find_openings(result, config), motion[0])
    env = gym.make(mine_nav_env.ENV_ID, scenario=family, **env_kwargs)
    world_env = env.unwrapped
    sense = world_env._sense

    last: list[tuple[float, float, float] | None] = [None]  # the sensor's pose at the previous scan

    def sense_and_move() -> object:
        x, y, th = world_env._world.sensor_pose()  # after this step's physics: this scan's pose
        if last[0] is None:
            motion[0] = (0.0, 0.0, 0.0)
        else:
            px, py, pth = last[0]
            c, s = math.cos(pth), math.sin(pth)
            motion[0] = (c * (x - px) + s * (y - py), -s * (x - px) + c * (y - py), math.remainder(th - pth, math.tau))
        last[0] = (x, y, th)
        return sense()

    world_env._sense = sense_and_move
    pid = PIDFollower.for_env(env)
    ok = []
    for seed in range(first, first + episodes):
        tracker.reset()
        last[0] = None
        obs, info = env.reset(seed=seed)
        pid.reset()
        while True:
            obs, _, terminated, truncated, info = env.step(pid.act(obs))
            if terminated or truncated:
                break
        ok.append(info["success"])
    failed = [first + i for i, v in enumerate(ok) if not v]
    print(f"{family} {mode}: {100 * np.mean(ok):.1f} % finished; failed {failed}")


if __name__ == "__main__":
    main()
