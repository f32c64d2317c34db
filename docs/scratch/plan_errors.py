"""Where the PID's junction plans put the turn's corner and the branch's axis, against the truth
(README, hand-made scenarios and the new families), per episode.

    python docs/scratch/plan_errors.py FAMILY SEED EPISODES [--failures] [--pid-FIELD VALUE ...]

For each turn the PID plans, when its front axle comes within ``branch_freeze`` of the planned
corner (the corner no longer moves): the corner's error along and across the drift and the
axis's error, against ``corner_estimates.true_corner``, and whether the episode succeeded. It
reads the follower's plan on purpose: an experiment, not an interface.
"""

from __future__ import annotations

import argparse
import math

import gymnasium as gym
import numpy as np
from corner_estimates import true_corner

import mine_nav_env
from agents.pid import PIDFollower, PIDGains
from mine_nav_common.options import add_config_arguments, config_from_arguments


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("seed", type=int)
    ap.add_argument("episodes", type=int)
    ap.add_argument("--failures", action="store_true", help="print the failed episodes' plans only")
    add_config_arguments(ap, PIDGains, "pid")
    args = ap.parse_args()
    env = gym.make(mine_nav_env.ENV_ID, scenario=args.scenario)
    pid = PIDFollower.for_env(env, config_from_arguments(args, PIDGains, "pid"))
    l1 = pid.l1
    for seed in range(args.seed, args.seed + args.episodes):
        obs, info = env.reset(seed=seed)
        pid.reset()
        plans = []  # [front axle pose when the plan was laid, true corner and axis, frozen plan]
        while True:
            x, y, th = info["pose"]
            planned = pid.plan is not None
            obs, _, term, trunc, next_info = env.step(pid.act(obs))
            if pid.plan is not None and not planned and not pid._exit:
                plans.append(
                    [(x + l1 * math.cos(th), y + l1 * math.sin(th), th), true_corner(env, info["progress"]), None]
                )
            if plans and plans[-1][2] is None and pid.plan is not None and not pid._exit:
                if math.dist(pid.pose[:2], pid._corner) < pid.gains.branch_freeze:
                    plans[-1][2] = (pid._corner.copy(), pid._axis)
            info = next_info
            if term or trunc:
                break
        if args.failures and info["success"]:
            continue
        for (x0, y0, th0), truth, frozen in plans:
            if truth is None or frozen is None:
                print(f"seed {seed}: a plan without a frozen corner or a turn ahead, success {info['success']}")
                continue
            c, s = math.cos(th0), math.sin(th0)
            corner = np.array([x0 + c * frozen[0][0] - s * frozen[0][1], y0 + s * frozen[0][0] + c * frozen[0][1]])
            rel = corner - truth[0]
            turn = math.degrees(math.remainder(truth[1] - th0, math.tau))
            axis = math.degrees(math.remainder(frozen[1] + th0 - truth[1], math.tau))
            print(
                f"seed {seed}: turn {turn:+.0f} deg, corner {rel @ (c, s):+.2f} m along, {rel @ (-s, c):+.2f} m "
                f"across, axis {axis:+.1f} deg, success {info['success']}"
            )


if __name__ == "__main__":
    main()
