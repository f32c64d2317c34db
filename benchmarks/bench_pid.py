"""The PID follower's cost per step: with the blind turn and the shield (the default, reading the raw
scan) against the classic follower on the edges alone, on the same observations, in one run.

Target (issue 43): a step of the default follower <= 1.3 x the classic follower's.

The observations are recorded first, driving the default follower through whole episodes of the
junction families on the ``both`` observation; then each follower replays them episode by
episode (reset at each start), its ``act`` alone timed, the two in turns round after round.

    python benchmarks/bench_pid.py [--episodes 6]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
from _timing import pin_one_core

from agents import EDGES_ONLY, PIDFollower
from mine_nav_env import ENV_ID

FAMILIES = ("intersection", "irregular_intersection", "multi_intersection", "y_junction")


def record(episodes: int) -> list[list[dict[str, np.ndarray]]]:
    """Observations of whole episodes driven by the default follower, per episode."""
    out = []
    for family in FAMILIES:
        env = gym.make(ENV_ID, scenario=family, observation="both")
        pid = PIDFollower.for_env(env)
        for seed in range(episodes):
            obs, _ = env.reset(seed=seed)
            pid.reset()
            steps = [obs]
            while True:
                obs, _, term, trunc, _ = env.step(pid.act(obs))
                steps.append(obs)
                if term or trunc:
                    break
            out.append(steps)
    return out


def replay_time(pid: PIDFollower, episodes: list[list], edges_only: bool) -> tuple[float, int]:
    """Seconds in ``act`` over every step of the episodes, and the number of steps."""
    clock, total, n = time.perf_counter, 0.0, 0
    for steps in episodes:
        pid.reset()
        for obs in steps:
            o = obs["edges"] if edges_only else obs
            t = clock()
            pid.act(o)
            total += clock() - t
            n += 1
    return total, n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=6, help="episodes per family")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    pin_one_core()
    episodes = record(args.episodes)
    env = gym.make(ENV_ID, observation="both")
    followers = {
        "classic (edges only)": (PIDFollower.for_env(env, EDGES_ONLY), True),
        "default": (PIDFollower.for_env(env), False),
    }
    times: dict[str, list[float]] = {name: [] for name in followers}
    for _ in range(args.rounds):
        for name, (pid, edges_only) in followers.items():
            total, n = replay_time(pid, episodes, edges_only)
            times[name].append(total / n * 1e6)
    steps = sum(len(e) for e in episodes)
    print(f"{ENV_ID}, {len(episodes)} episodes of {', '.join(FAMILIES)}, {steps} steps, {args.rounds} rounds")
    for name, t in times.items():
        print(f"  {name:22s} {np.median(t):7.1f} us per step (rounds: {', '.join(f'{x:.1f}' for x in t)})")
    ratio = np.median(times["default"]) / np.median(times["classic (edges only)"])
    print(f"  default / classic = {ratio:.2f} x  (target <= 1.3)")


if __name__ == "__main__":
    main()
