"""Dump what the openings finder reports, to check that a change leaves it bitwise the same.

    python docs/scratch/openings_dump.py OUT.pkl            # at each of two commits
    python docs/scratch/openings_dump.py --compare A.pkl B.pkl

The dump: ``find_openings`` (the detector's defaults and ``V2_OPENINGS``) on 150 noisy scans per
family from random poses near junctions, and the ``MineNav-v2`` edges observations of the PID
driving three episodes each of three junction families.
"""

from __future__ import annotations

import argparse
import math
import pickle

import gymnasium as gym
import numpy as np

from agents.pid import PIDFollower
from detector import detect, find_openings
from mine_nav_env import generate
from mine_nav_env.config import V2_OPENINGS
from mine_nav_env.sim.geometry import pose_on_route
from mine_nav_env.sim.lidar import LidarConfig, scan

FAMILIES = (
    "intersection", "multi_intersection", "irregular_intersection", "stope", "y_junction",
    "slashed_crosscut", "narrow_rough", "turn", "straight",
)  # fmt: skip


def dump() -> tuple[list, list]:
    lidar = LidarConfig()
    found = []
    rng = np.random.default_rng(123)
    for family in FAMILIES:
        for _ in range(150):
            scenario = generate(family, rng)
            s = 1.0
            if scenario.junctions:
                s = scenario.junctions[int(rng.integers(len(scenario.junctions)))].s + float(rng.uniform(-18.0, 3.0))
            pose = pose_on_route(scenario.route, max(s, 1.0), rng.uniform(-0.8, 0.8), math.radians(rng.uniform(-5, 5)))
            result = detect(scan(scenario.wall_segments(), pose, lidar, rng), lidar.angles, rng=rng)
            found += [[tuple(o) for o in find_openings(result, cfg)] for cfg in (None, V2_OPENINGS)]
    observations = []
    for family in ("irregular_intersection", "stope", "multi_intersection"):
        env = gym.make("MineNav-v2", scenario=family)
        pid = PIDFollower.for_env(env)
        for seed in range(3):
            obs, _ = env.reset(seed=seed)
            pid.reset()
            for _ in range(400):
                observations.append(obs.copy())
                obs, _, terminated, truncated, _ = env.step(pid.act(obs))
                if terminated or truncated:
                    break
    return found, observations


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", nargs="?")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"))
    args = ap.parse_args()
    if args.compare:
        (fa, oa), (fb, ob) = (pickle.loads(open(p, "rb").read()) for p in args.compare)
        same_obs = len(oa) == len(ob) and all(np.array_equal(x, y) for x, y in zip(oa, ob, strict=True))
        print(f"openings: {len(fa)} scans, {'the same' if fa == fb else 'DIFFERENT'}")
        print(f"observations: {len(oa)} steps, {'the same' if same_obs else 'DIFFERENT'}")
        return
    if not args.out:
        ap.error("give OUT.pkl or --compare A B")
    with open(args.out, "wb") as f:
        pickle.dump(dump(), f)


if __name__ == "__main__":
    main()
