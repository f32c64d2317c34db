"""Soak: a million random-action steps over every family and observation mode, resets included.

    python benchmarks/soak.py [--steps 1000000] [--max-growth-mb 20]

Fails (exit 1) on any exception, any non-finite observation or reward, an observation outside its
space, or resident memory growing more than ``--max-growth-mb`` after the warm-up (the first 5 %
of the steps, which fill numba's and the allocator's caches). Prints its figures as it goes.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
import traceback

import gymnasium as gym
import numpy as np

from mine_nav_env import ENV_ID, FAMILIES  # importing mine_nav_env registers the env


def rss_mb() -> float:
    """Resident memory of this process, MB (Linux /proc)."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def finite(obs: object) -> bool:
    if isinstance(obs, dict):
        return all(finite(v) for v in obs.values())
    return bool(np.isfinite(obs).all())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--max-growth-mb", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    combos = list(itertools.product(FAMILIES, ("edges", "scan", "both")))
    envs = {c: gym.make(ENV_ID, scenario=c[0], observation=c[1]) for c in combos}
    rng = np.random.default_rng(args.seed)
    per_combo = max(1, args.steps // len(combos))
    chunk = max(1, per_combo // 20)  # each env runs in turns of this many steps
    for k, env in enumerate(envs.values()):
        env.reset(seed=args.seed + k)
    done_steps = resets = 0
    warm_rss, t0, failures = None, time.time(), []
    try:
        while done_steps < per_combo * len(combos):
            for c, env in envs.items():
                for _ in range(chunk):
                    o, r, term, trunc, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
                    if not (finite(o) and np.isfinite(r) and env.observation_space.contains(o)):
                        failures.append(f"{c}: a non-finite or out-of-space observation or reward at step {done_steps}")
                    if term or trunc:
                        env.reset()
                        resets += 1
                    done_steps += 1
            if warm_rss is None and done_steps >= 0.05 * args.steps:
                warm_rss = rss_mb()
                print(f"warm-up done at {done_steps} steps: {warm_rss:.1f} MB resident", flush=True)
            if done_steps % max(1, args.steps // 10) < chunk * len(combos):
                rate = done_steps / (time.time() - t0)
                print(f"{done_steps:>9d} steps, {resets} resets, {rss_mb():.1f} MB, {rate:.0f} steps/s", flush=True)
            if failures:
                break
    except Exception:
        failures.append(traceback.format_exc())
    growth = rss_mb() - (warm_rss if warm_rss is not None else rss_mb())
    minutes = (time.time() - t0) / 60
    print(
        f"{done_steps} steps over {len(combos)} family x observation pairs, {resets} resets, "
        f"{minutes:.1f} min; resident memory growth after warm-up {growth:+.1f} MB (limit {args.max_growth_mb} MB)"
    )
    if growth > args.max_growth_mb:
        failures.append(f"resident memory grew {growth:.1f} MB after the warm-up")
    for f in failures[:5]:
        print("FAILED:", f)
    print("soak:", "FAILED" if failures else "passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
