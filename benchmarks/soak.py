"""Soak: a million steps over every family, the PID driving the ``both`` observation with its
shield and random actions on every observation mode, resets included.

    python benchmarks/soak.py [--steps 1000000] [--max-growth-mb 20] [--max-drift 0.25]

Fails (exit 1) on any exception, any non-finite observation or reward, an observation outside its
space, resident memory growing more than ``--max-growth-mb`` after the warm-up (the first 5 % of
the steps, which fill numba's and the allocator's caches), or episodes per CPU second in the last tenth
of the run off those of the first tenth by more than ``--max-drift``. Prints its figures as it goes.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
import traceback

import gymnasium as gym
import numpy as np

from agents import PIDFollower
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
    ap.add_argument("--max-drift", type=float, default=0.25, help="relative change of episodes/s, first to last tenth")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    combos = list(itertools.product(FAMILIES, ("pid", "edges", "scan", "both")))
    envs = {c: gym.make(ENV_ID, scenario=c[0], observation="both" if c[1] == "pid" else c[1]) for c in combos}
    pids = {c: PIDFollower.for_env(env) for c, env in envs.items() if c[1] == "pid"}
    rng = np.random.default_rng(args.seed)
    per_combo = max(1, args.steps // len(combos))
    chunk = max(1, per_combo // 20)  # each env runs in turns of this many steps
    last = {}
    for k, (c, env) in enumerate(envs.items()):
        last[c], _ = env.reset(seed=args.seed + k)
        if c in pids:
            pids[c].reset()
    total = per_combo * len(combos)
    tenths = np.zeros(10)  # episodes ended in each tenth of the steps
    times = np.zeros(10)  # CPU seconds spent in each tenth: other processes on the machine do not count
    done_steps = resets = 0
    warm_rss, t0, failures = None, time.time(), []
    try:
        while done_steps < total:
            tick = time.process_time()
            for c, env in envs.items():
                for _ in range(chunk):
                    pid = pids.get(c)
                    action = pid.act(last[c]) if pid else rng.uniform(-1, 1, 2).astype(np.float32)
                    o, r, term, trunc, _ = env.step(action)
                    if not (finite(o) and np.isfinite(r) and env.observation_space.contains(o)):
                        failures.append(f"{c}: a non-finite or out-of-space observation or reward at step {done_steps}")
                    if term or trunc:
                        o, _ = env.reset()
                        if pid:
                            pid.reset()
                        resets += 1
                        tenths[min(9, done_steps * 10 // total)] += 1
                    last[c] = o
                    done_steps += 1
            times[min(9, (done_steps - 1) * 10 // total)] += time.process_time() - tick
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
    rates = tenths / np.maximum(times, 1e-9)
    drift = rates[-1] / rates[0] - 1.0 if rates[0] > 0 else float("nan")
    print(
        f"{done_steps} steps over {len(combos)} family x driver pairs (the PID on both; random actions on edges, "
        f"scan, both), {resets} resets, {minutes:.1f} min; resident memory growth after warm-up {growth:+.1f} MB "
        f"(limit {args.max_growth_mb} MB); episodes per CPU second by tenth {', '.join(f'{x:.1f}' for x in rates)}: "
        f"last / first {drift:+.0%} (limit +-{args.max_drift:.0%})"
    )
    if growth > args.max_growth_mb:
        failures.append(f"resident memory grew {growth:.1f} MB after the warm-up")
    if done_steps >= total and not abs(drift) <= args.max_drift:
        failures.append(f"episodes per CPU second changed by {drift:+.0%} from the first tenth to the last")
    for f in failures[:5]:
        print("FAILED:", f)
    print("soak:", "FAILED" if failures else "passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
