"""Grid search that chose the PID follower's default gains.

    python -m agents.tune_pid [--episodes 6] [--workers 2] [--json runs/tune_pid.json]

Each candidate drives seeded episodes of the straight, turn and intersection families; the
score is the mean success rate minus 0.1 x the mean lateral error RMS (m). The best candidates
are printed as a table. The defaults in ``PIDGains`` are the winner of the run recorded in the
README.
"""

from __future__ import annotations

import argparse
import itertools
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from mine_nav_env import ENV_ID  # importing mine_nav_env registers the env

from .oracle import OracleFollower
from .pid import PIDFollower, PIDGains

FAMILIES = ("straight", "turn", "intersection")
GRID = {
    "kp": [0.25, 0.35, 0.5],
    "look_ahead": [5.0, 6.0, 7.0],
    "turn_delay": [8.0, 9.0],
    "pursuit_distance": [5.0],
}


def score(gains: PIDGains, episodes: int, oracle: bool = False) -> dict:
    """Success rate and lateral RMS per family for one set of gains."""
    out = {}
    for fam in FAMILIES:
        env = gym.make(ENV_ID, scenario=fam, observation="both")  # the PID reads the raw scan at junctions
        ctrl = (OracleFollower if oracle else PIDFollower).for_env(env, gains)
        wins, lat = 0, []
        for ep in range(episodes):
            obs, info = env.reset(seed=10_000 + ep)
            ctrl.reset()
            while True:
                act = ctrl.act_info(obs, info) if oracle else ctrl.act(obs)
                obs, _, term, trunc, info = env.step(act)
                lat.append(info["lateral_error"])
                if term or trunc:
                    break
            wins += bool(info["success"])
        out[fam] = {"success": wins / episodes, "lateral_rms": float(np.sqrt(np.mean(np.square(lat))))}
        env.close()
    out["score"] = float(
        np.mean([out[f]["success"] for f in FAMILIES]) - 0.1 * np.mean([out[f]["lateral_rms"] for f in FAMILIES])
    )
    return out


def _job(args: tuple[dict, int, bool]) -> tuple[dict, dict]:
    params, episodes, oracle = args
    return params, score(PIDGains().replace(**params), episodes, oracle)


def main(argv: list[str] | None = None) -> list[tuple[dict, dict]]:
    ap = argparse.ArgumentParser(prog="python -m agents.tune_pid", description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=6)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--oracle", action="store_true", help="tune the ground-truth oracle's speed and loop gains instead")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    keys = list(GRID)
    combos = [dict(zip(keys, values, strict=True)) for values in itertools.product(*GRID.values())]
    results = []
    with ProcessPoolExecutor(args.workers) as pool:
        jobs = pool.map(_job, [(c, args.episodes, args.oracle) for c in combos])
        for item in tqdm(jobs, total=len(combos), desc="PID gains"):
            results.append(item)
    results.sort(key=lambda r: -r[1]["score"])
    print(f"{'score':>6s} " + " ".join(f"{k:>14s}" for k in keys) + " " + " ".join(f"{f:>22s}" for f in FAMILIES))
    for params, res in results[:10]:
        cells = " ".join(f"{res[f]['success']:10.2f} / {res[f]['lateral_rms']:5.2f} m" for f in FAMILIES)
        print(f"{res['score']:6.3f} " + " ".join(f"{params[k]:14g}" for k in keys) + " " + cells)
    best = PIDGains().replace(**results[0][0])
    print(f"best: {best}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps([{"params": p, "result": r} for p, r in results], indent=1))
    return results


if __name__ == "__main__":
    main()
