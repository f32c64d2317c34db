"""Environment throughput on the multi_intersection family, single process.

Reference measured in the same run: Gymnasium's Pendulum-v1 (both through ``gymnasium.make``).
Targets (issue 2): observation "scan" >= 10,000 steps/s, "edges" >= 6,000 steps/s.

The policy is a fixed gentle action; resets are counted in the time, and the time of the
steps alone is printed too, then where a step's time goes (the pieces timed on their own).

    python benchmarks/bench_env.py [--steps 20000]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
from _timing import pin_one_core

import mine_nav_env  # noqa: F401  (registers MineNav-v0)


def steps_per_second(env: gym.Env, steps: int, action: np.ndarray) -> tuple[float, float, int]:
    """(steps/s including resets, steps/s of the steps alone, number of resets)."""
    env.reset(seed=0)
    resets, in_reset = 0, 0.0
    t = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(action)
        if term or trunc:
            r = time.perf_counter()
            env.reset()
            in_reset += time.perf_counter() - r
            resets += 1
    total = time.perf_counter() - t
    return steps / total, steps / (total - in_reset), resets


def breakdown(steps: int) -> None:
    """Median time of each stage of a step, on the states of a short drive (us)."""
    env = gym.make("MineNav-v0", scenario="multi_intersection", observation="edges").unwrapped
    rng = np.random.default_rng(0)
    parts: dict[str, list[float]] = {"physics (2 sub-steps, contact)": [], "lidar + truth (sense)": [], "detector": []}
    resets = []
    env.reset(seed=0)
    for _ in range(steps):
        world = env._world
        t0 = time.perf_counter()
        world.step(0.0, 2.4)
        t1 = time.perf_counter()
        sensed = world.sense(rng, env._s)
        t2 = time.perf_counter()
        env._detector.features(sensed.ranges, rng=rng)
        t3 = time.perf_counter()
        for key, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2), strict=True):
            parts[key].append(dt)
        if world.collided or sensed.progress > world.route_length - 5.0:
            r = time.perf_counter()
            env.reset()
            resets.append(time.perf_counter() - r)
    for key, times in parts.items():
        print(f"  {key:34s} {np.median(times) * 1e6:7.1f} us")
    print(f"  {'reset (new roadway)':34s} {np.median(resets) * 1e3:7.2f} ms")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    args = ap.parse_args()
    pin_one_core()
    pend = gym.make("Pendulum-v1")
    pend_sps, _, _ = steps_per_second(pend, args.steps, np.array([0.1], dtype=np.float32))
    print(f"Pendulum-v1                       {pend_sps:9.0f} steps/s")
    action = np.array([0.0, 0.2], dtype=np.float32)
    targets = {"scan": 10_000, "edges": 6_000}
    for obs in ("scan", "edges"):
        env = gym.make("MineNav-v0", scenario="multi_intersection", observation=obs)
        sps, step_only, resets = steps_per_second(env, args.steps, action)
        print(
            f"MineNav-v0 {obs:6s} multi_intersection {sps:9.0f} steps/s with {resets} resets, {step_only:7.0f} steps alone"
            f"  = {sps / pend_sps:.3f} x Pendulum-v1  (target {targets[obs]:,})"
        )
    print("where a step's time goes (medians):")
    breakdown(min(args.steps, 5000))


if __name__ == "__main__":
    main()
