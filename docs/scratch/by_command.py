"""Intersection success of a PPO checkpoint by the junction's command and branch count (and the
side of a single branch).

    python docs/scratch/by_command.py RUN/final [EPISODES]      # a saved policy, driven as it was trained
    python docs/scratch/by_command.py CHECKPOINT.zip VECNORMALIZE.pkl [EPISODES] [ENV_KWARGS_JSON] [--mirror left|right]

Episodes are seeds 7000, 7001, ... of the intersection family; ``--mirror right`` drives the
policy behind ``agents.symmetry.MirrorLatch``, which shows every right turn as the mirror-image
left turn (``PPOConfig.mirror_turn``; ``left`` the other way round). A scan policy trained with
``scan_state`` needs ``{"observation": "scan", "scan_state": true, ...}`` in ENV_KWARGS_JSON.
"""

import collections
import json
import pickle
import sys
from pathlib import Path

import torch
from stable_baselines3 import PPO

from agents.ppo import LoadedPolicy, load_policy
from mine_nav_env import MineNavEnv


def main() -> None:
    args = sys.argv[1:]
    mirror = None
    if "--mirror" in args:
        at = args.index("--mirror")
        mirror = args[at + 1]
        del args[at : at + 2]
    torch.set_num_threads(1)
    if Path(args[0]).is_dir():
        policy = load_policy(args[0])
        driver = policy.driver()
        episodes = int(args[1]) if len(args) > 1 else 40
        env = MineNavEnv(scenario="intersection", observation=policy.observation, **policy.env_options)
    else:
        model = PPO.load(args[0], device="cpu")
        stats = pickle.load(open(args[1], "rb"))
        episodes = int(args[2]) if len(args) > 2 else 40
        env_kwargs = json.loads(args[3]) if len(args) > 3 else {}
        env = MineNavEnv(scenario="intersection", **env_kwargs)
        meta = {"observation": env_kwargs.get("observation", "edges"), "ppo": {"mirror_turn": mirror or "none"}}
        driver = LoadedPolicy(model, stats, meta).driver()
    results = collections.defaultdict(collections.Counter)
    for ep in range(episodes):
        obs, info = env.reset(seed=7000 + ep)
        junction = env.scenario.junctions[0]
        driver.reset()
        while True:
            obs, _, terminated, truncated, info = env.step(driver.act(obs))
            if terminated or truncated:
                break
        outcome = "success" if info["success"] else "collision" if info["collision"] else \
            "off_route" if info["off_route"] else "truncated"  # fmt: skip
        kind = f"{len(junction.branches)}-branch"
        if len(junction.branches) == 1:
            kind += " (to the left)" if junction.branches[0].side > 0 else " (to the right)"
        results[("left", "straight on", "right")[int(junction.command)], kind][outcome] += 1
    for (command, kind), counts in sorted(results.items()):
        print(f"{command}, {kind}: {counts['success']}/{sum(counts.values())} {dict(counts)}")


if __name__ == "__main__":
    main()
