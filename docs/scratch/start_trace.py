"""A saved policy's first steps from the start of some episodes: the start's clearance and pose
error, then each step's action (steering, speed), whether its mirror was up, and the clearance.

    python docs/scratch/start_trace.py RUN/final FAMILY SEED ...
"""

import sys

import numpy as np

from agents.ppo import load_policy
from mine_nav_env import MineNavEnv


def main() -> None:
    run, family, seeds = sys.argv[1], sys.argv[2], [int(s) for s in sys.argv[3:]]
    policy = load_policy(run)
    driver = policy.driver()
    env = MineNavEnv(scenario=family, observation=policy.observation, **policy.env_options)
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        driver.reset()
        print(f"seed {seed}: clearance {info['clearance']:.2f} m, lateral {info['lateral_error']:+.2f} m, "
              f"heading {np.degrees(info['heading_error']):+.1f} deg")  # fmt: skip
        for _ in range(10):
            action = driver.act(obs)
            up = driver.mirror is not None and driver.mirror.up
            obs, _, terminated, truncated, info = env.step(action)
            print(f"  action {np.round(action, 2)}, mirror {'up' if up else 'down'}, clearance {info['clearance']:.2f} m, "
                  f"articulation {np.degrees(info['articulation']):+.1f} deg{', collision' if info['collision'] else ''}")  # fmt: skip
            if terminated or truncated:
                break


if __name__ == "__main__":
    main()
