"""Environment throughput on the multi_intersection family, single process.

Reference measured in the same run: Gymnasium's Pendulum-v1 (both through ``gymnasium.make``).
Targets (issue 2): observation "scan" >= 10,000 steps/s, "edges" >= 6,000 steps/s.

Only ``env.step`` and ``env.reset`` are timed, resets included. The headline drives whole
episodes: ``agents.OracleFollower`` (pure pursuit of the true route, computed outside the
timed calls) takes the loader to the goal, about 630 steps an episode. A stress line holds a
fixed action instead, which crashes about every 150 steps, so resets weigh four times more.
A third line gives ``edges`` without the commanded branch (``branch=False``, v1's observation).
Then the price of each observation (issue 43's targets, a ``MineNav-v3`` step of ``edges`` <= 1.2x
one of ``scan``, ``both`` <= 1.3x), on v3 and on the newest version: one oracle drive per
observation, advanced in turns round after round (a machine whose speed drifts slows all alike),
steps alone timed and the resets apart. Then the native vector env (``gymnasium.make_vec(ENV_ID, num_envs=N)``, N loaders in this
process, next-step autoreset) for N = 1, 4, 16, 64, a slow straight-ahead action (resets
included). Last, where a step's time goes (the pieces timed on their own).

    python benchmarks/bench_env.py [--steps 20000]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from _timing import pin_one_core

from agents.oracle import OracleFollower
from mine_nav_env import ENV_ID, env_id  # importing mine_nav_env registers the env
from mine_nav_env.observation import edge_tracker

Act = Callable[[object, dict], np.ndarray]


def fixed(action: np.ndarray) -> Act:
    return lambda obs, info: action


class Drive:
    """An env driven by ``act(obs, info)``, advanced some steps at a time; only env calls are timed.

    ``on_reset()`` runs after every reset, untimed. ``in_step``: seconds in ``env.step`` so far;
    ``resets``: the seconds of each reset after the first.
    """

    def __init__(self, env: gym.Env, act: Act, on_reset: Callable[[], None] = lambda: None) -> None:
        self.env, self.act, self.on_reset = env, act, on_reset
        self.obs, self.info = env.reset(seed=0)
        on_reset()
        self.in_step, self.resets = 0.0, []

    def advance(self, steps: int) -> None:
        clock = time.perf_counter
        for _ in range(steps):
            action = self.act(self.obs, self.info)
            t = clock()
            self.obs, _, term, trunc, self.info = self.env.step(action)
            self.in_step += clock() - t
            if term or trunc:
                t = clock()
                self.obs, self.info = self.env.reset()
                self.resets.append(clock() - t)
                self.on_reset()


def steps_per_second(env: gym.Env, steps: int, act: Act, on_reset: Callable[[], None] = lambda: None):
    """(steps/s including resets, steps/s of the steps alone, number of resets) of ``Drive(env, act, on_reset)``."""
    drive = Drive(env, act, on_reset)
    drive.advance(steps)
    return steps / (drive.in_step + sum(drive.resets)), steps / drive.in_step, len(drive.resets)


def observation_costs(version: int, steps: int, rounds: int = 10) -> dict[str, tuple[float, float]]:
    """Per observation, (median us per step, median ms per reset) of oracle drives on
    multi_intersection, the drives advanced ``steps // rounds`` steps each in turns."""
    drives = {}
    for obs in ("scan", "edges", "both"):
        env = gym.make(env_id(version), scenario="multi_intersection", observation=obs)
        follower = OracleFollower(env)  # reads each new route after a reset
        drives[obs] = Drive(env, follower.act_info, follower.reset)
    per_round = steps // rounds
    step_us: dict[str, list[float]] = {obs: [] for obs in drives}
    for _ in range(rounds):
        for obs, drive in drives.items():
            before = drive.in_step
            drive.advance(per_round)
            step_us[obs].append((drive.in_step - before) / per_round * 1e6)
    return {
        obs: (float(np.median(step_us[obs])), float(np.median(drive.resets or [np.nan])) * 1e3)
        for obs, drive in drives.items()
    }


def vector_steps_per_second(observation: str, n: int, steps: int) -> float:
    """Env steps per second (summed over the N loaders) of the native vector env, resets included."""
    venv = gym.make_vec(ENV_ID, num_envs=n, scenario="multi_intersection", observation=observation)
    venv.reset(seed=0)
    action = np.tile(np.float32([0.0, -0.5]), (n, 1))
    calls = max(1, steps // n)
    t = time.perf_counter()
    for _ in range(calls):
        venv.step(action)
    rate = calls * n / (time.perf_counter() - t)
    venv.close()
    return rate


def breakdown(steps: int) -> None:
    """Median time of each stage of a step, on the states of a short drive (us)."""
    env = gym.make(ENV_ID, scenario="multi_intersection", observation="edges").unwrapped
    tracker = edge_tracker(env.config)
    rng = np.random.default_rng(0)
    parts: dict[str, list[float]] = {
        "physics (2 sub-steps, contact)": [], "lidar + truth (sense)": [], "detector (features)": [],
        "detector + openings (env pass)": [],
    }  # fmt: skip
    resets = []
    env.reset(seed=0)
    for _ in range(steps):
        world = env._world
        t0 = time.perf_counter()
        world.step(0.0, 2.4)
        t1 = time.perf_counter()
        sensed = world.sense(rng, env._s)
        t2 = time.perf_counter()
        tracker.features(sensed.ranges, rng=rng)
        t3 = time.perf_counter()
        tracker.openings(sensed.ranges, rng=rng)
        t4 = time.perf_counter()
        for key, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3), strict=True):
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
    pend_sps, _, _ = steps_per_second(gym.make("Pendulum-v1"), args.steps, fixed(np.array([0.1], dtype=np.float32)))
    print(f"Pendulum-v1 {pend_sps:37.0f} steps/s")
    targets = {"scan": 10_000, "edges": 6_000}
    for oracle in (True, False):
        print(
            "episodes driven to the goal by the oracle follower:"
            if oracle
            else "stress: a fixed action, crashing about every 150 steps:"
        )
        for obs, branch in (("scan", True), ("edges", True), ("edges", False)):
            env = gym.make(ENV_ID, scenario="multi_intersection", observation=obs, branch=branch)
            if oracle:
                follower = OracleFollower(env)  # reads each new route after a reset
                sps, step_only, resets = steps_per_second(env, args.steps, follower.act_info, follower.reset)
            else:
                sps, step_only, resets = steps_per_second(env, args.steps, fixed(np.array([0.0, 0.2], np.float32)))
            label = obs if branch or obs == "scan" else "edges without the branch (v1's)"
            print(
                f"  {ENV_ID} {label:5s} {sps:9.0f} steps/s with {resets:3d} resets, {step_only:6.0f} steps alone"
                f"  = {sps / pend_sps:.3f} x Pendulum-v1  (target {targets[obs]:,})"
            )
    print("the price of each observation, steps alone, in turns (resets apart):")
    for version in sorted({3, int(ENV_ID.rsplit("v", 1)[1])}):
        costs = observation_costs(version, args.steps)
        scan_us = costs["scan"][0]
        for obs, (us, ms) in costs.items():
            target = {"edges": "  (target <= 1.2x)", "both": "  (target <= 1.3x)"}.get(obs, "") if version == 3 else ""
            print(
                f"  {env_id(version)} {obs:5s} {us:6.1f} us a step = {us / scan_us:.2f}x scan{target};"
                f"  a reset {ms:6.2f} ms"
            )
    print("native vector env, N loaders in this process (env steps/s over all N):")
    for obs in ("edges", "scan"):
        rates = [vector_steps_per_second(obs, n, min(args.steps, 8000)) for n in (1, 4, 16, 64)]
        cells = "  ".join(f"N={n}: {r:6.0f}" for n, r in zip((1, 4, 16, 64), rates, strict=True))
        print(f"  {ENV_ID} {obs:5s} {cells}  ({rates[2] / pend_sps:.3f} x Pendulum-v1 at N=16)")
    print("where a step's time goes (medians):")
    breakdown(min(args.steps, 5000))


if __name__ == "__main__":
    main()
