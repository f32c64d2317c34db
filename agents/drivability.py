"""Can the loader take the roadways the generator draws? The ground-truth oracle drives many of them.

    python -m agents.drivability [--episodes 1000] [--seed 7000] [--families a,b] [--roadway JSON]
        [--workers N] [--env-version N] [--json PATH]

Per family: the share the oracle finishes, and every failure by kind with its seed: a collision at
the first step (the start pose already touches a wall: start noise, not the layout), a collision
later, leaving the route, stalling, the time limit. A layout the oracle, which follows the true
route, cannot finish is one the loader cannot take along the route the generator drew.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym

from mine_nav_common.atomic import write_text
from mine_nav_common.cli import ArgumentParser
from mine_nav_common.parallel import default_workers, run_tasks
from mine_nav_env import ENV_ID, FAMILIES  # importing mine_nav_env registers the env
from mine_nav_env.config import VERSIONS, env_id

from .oracle import OracleFollower

KINDS = ("collision_at_start", "collision", "off_route", "stalled", "time_limit")


def drive(
    family: str, episodes: int, seed: int, roadway: dict[str, Any], env_id: str = ENV_ID, workers: int = 1
) -> dict[str, Any]:
    """The oracle on ``episodes`` roadways of a family in ``env_id``, seeds ``seed``, ``seed + 1``,
    ...; over ``workers`` processes (the result does not depend on it)."""
    chunk = max(1, math.ceil(episodes / (4 * workers)))
    parts = run_tasks(
        lambda first: _failures(family, range(first, min(first + chunk, episodes)), seed, roadway, env_id),
        list(range(0, episodes, chunk)),
        workers,
        lambda first: f"the oracle on {family}, seeds from {seed + first}",
    )
    failures = {k: sorted(s for part in parts for s in part[k]) for k in KINDS}
    failed = sum(len(v) for v in failures.values())
    return {"episodes": episodes, "finished": (episodes - failed) / episodes, "failures": failures}


def _failures(family: str, episodes: range, seed: int, roadway: dict[str, Any], env_id: str) -> dict[str, list[int]]:
    env = gym.make(env_id, scenario=family, roadway=roadway)
    oracle = OracleFollower.for_env(env)
    failures: dict[str, list[int]] = {k: [] for k in KINDS}
    for i in episodes:
        obs, info = env.reset(seed=seed + i)
        oracle.reset()
        steps = 0
        while True:
            obs, _, terminated, truncated, info = env.step(oracle.act_info(obs, info))
            steps += 1
            if terminated or truncated:
                break
        if info["success"]:
            continue
        if info["collision"]:
            kind = "collision_at_start" if steps == 1 else "collision"
        else:
            kind = "off_route" if info["off_route"] else "stalled" if info["stalled"] else "time_limit"
        failures[kind].append(seed + i)
    env.close()
    return failures


def main(argv: list[str] | None = None, prog: str | None = None) -> dict[str, Any]:
    ap = ArgumentParser(prog=prog or "python -m agents.drivability", description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=1000, help="roadways per family (default 1000)")
    ap.add_argument("--seed", type=int, default=7000)
    ap.add_argument("--families", default=",".join(FAMILIES), help="comma-separated (default: all)")
    ap.add_argument(
        "--roadway", type=json.loads, default={}, help="RoadwayConfig fields as JSON, e.g. '{\"exit_widening\": 6}'"
    )
    ap.add_argument(
        "--workers", type=int, default=default_workers(), help="processes (the results do not depend on it)"
    )
    ap.add_argument("--env-version", type=int, choices=sorted(VERSIONS), help=f"default: the newest, {ENV_ID}")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    families = [f for f in args.families.split(",") if f]
    bad = [f for f in families if f not in FAMILIES]
    if bad:
        ap.error(f"unknown families {bad}; valid: {list(FAMILIES)}")
    if args.episodes < 1:
        ap.error("--episodes must be >= 1")
    if args.workers < 1:
        ap.error("--workers must be >= 1")
    version = env_id(args.env_version)
    gym.make(version, roadway=args.roadway)  # one clear error for a bad --roadway before any work
    results = {f: drive(f, args.episodes, args.seed, args.roadway, version, args.workers) for f in families}
    print(
        f"oracle on {version}, {args.episodes} roadways per family from seed {args.seed}, "
        f"roadway {args.roadway or 'defaults'}"
    )
    print(f"{'family':24s} {'finished':>9s} " + " ".join(f"{k:>18s}" for k in KINDS))
    for f, r in results.items():
        counts = " ".join(f"{len(r['failures'][k]):18d}" for k in KINDS)
        print(f"{f:24s} {100 * r['finished']:8.1f}% {counts}")
    for f, r in results.items():
        for k in KINDS:
            if r["failures"][k] and k != "collision_at_start":
                print(f"  {f} {k}: seeds {r['failures'][k][:20]}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        record = {"env_id": version, "roadway": args.roadway, "seed": args.seed, "results": results}
        write_text(args.json, json.dumps(record, indent=1))
    return results


if __name__ == "__main__":
    main()
