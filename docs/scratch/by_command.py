"""Intersection success of a PPO checkpoint by the junction's command and branch count.

    python docs/scratch/by_command.py CHECKPOINT.zip VECNORMALIZE.pkl [EPISODES] [ENV_KWARGS_JSON] [--mirror left|right]

Episodes are seeds 7000, 7001, ... of the intersection family; ``--mirror left`` drives the
policy behind a mirror that shows every left turn as a right turn (the mirrored run's set-up;
``right`` the other way round).
"""

import collections
import json
import pickle
import sys

import numpy as np
import torch
from stable_baselines3 import PPO

from mine_nav_env import EDGE_BRANCH_LAYOUT as L
from mine_nav_env import MineNavEnv

SWAP = [(L.left_valid, L.right_valid), (L.left_distance, L.right_distance), (L.left_angle, L.right_angle),
        (L.left_free_ahead, L.right_free_ahead)]  # fmt: skip
NEGATE = [L.left_angle, L.right_angle, L.centre_offset, L.centre_heading, L.articulation, L.branch_bearing,
          L.branch_axis, L.branch_line_bearing]  # fmt: skip
COMMAND = list(range(L.size))[L.command]


def mirror(obs: np.ndarray) -> np.ndarray:
    """The edges observation of the mirror-image state (y -> -y)."""
    out = obs.copy()
    for a, b in SWAP:
        out[a], out[b] = obs[b], obs[a]
    out[NEGATE] = -out[NEGATE]
    out[COMMAND] = obs[COMMAND[::-1]]
    return out


def main() -> None:
    args = sys.argv[1:]
    side = None
    if "--mirror" in args:
        at = args.index("--mirror")
        side = ("left", "right").index(args[at + 1])
        del args[at : at + 2]
    torch.set_num_threads(1)
    model = PPO.load(args[0], device="cpu")
    stats = pickle.load(open(args[1], "rb"))
    episodes = int(args[2]) if len(args) > 2 else 40
    env = MineNavEnv(scenario="intersection", **(json.loads(args[3]) if len(args) > 3 else {}))
    results = collections.defaultdict(collections.Counter)
    for ep in range(episodes):
        obs, info = env.reset(seed=7000 + ep)
        junction = env.scenario.junctions[0]
        while True:
            flip = side is not None and obs[COMMAND[2 * side]] > 0.5
            o = mirror(obs) if flip else obs
            o = np.clip((o - stats.obs_rms.mean) / np.sqrt(stats.obs_rms.var + 1e-8), -10, 10)
            action, _ = model.predict(o, deterministic=True)
            if flip:
                action = np.array([-action[0], action[1]], dtype=np.float32)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        outcome = "success" if info["success"] else "collision" if info["collision"] else \
            "off_route" if info["off_route"] else "truncated"  # fmt: skip
        results[("left", "straight on", "right")[int(junction.command)], len(junction.branches)][outcome] += 1
    for (command, branches), counts in sorted(results.items()):
        print(f"{command}, {branches}-branch: {counts['success']}/{sum(counts.values())} {dict(counts)}")


if __name__ == "__main__":
    main()
