"""PPO training throughput: 4 envs of MineNav-v0 (edges) against Pendulum-v1, same settings.

Both use stable-baselines3 PPO with the project's hyperparameters (``agents.ppo.PPOConfig``),
``SubprocVecEnv`` with 4 workers and ``VecNormalize``, measured in the same run.
Target (issue 4): MineNav-v0 >= 0.8x Pendulum-v1's steps/s.

    python benchmarks/bench_train.py [--steps 40960]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import torch
from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

import mine_nav_env  # noqa: F401
from agents.ppo import PPOConfig, make_model


def _pendulum() -> gym.Env:
    return gym.make("Pendulum-v1")


def _minenav() -> gym.Env:
    return gym.make("MineNav-v0", scenario="mixed", observation="edges")


def steps_per_second(factory, steps: int) -> float:
    cfg = PPOConfig()
    venv = VecNormalize(SubprocVecEnv([factory] * 4, start_method="fork"))
    model = make_model(venv, cfg, seed=0)
    model.learn(4 * cfg.n_steps)  # warm-up: worker start, numba caches
    t = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    rate = steps / (time.perf_counter() - t)
    venv.close()
    return rate


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=40_960)
    args = ap.parse_args()
    torch.set_num_threads(1)
    pend = steps_per_second(_pendulum, args.steps)
    mine = steps_per_second(_minenav, args.steps)
    print(f"PPO, 4 SubprocVecEnv workers, {args.steps} steps")
    print(f"Pendulum-v1          {pend:8.0f} steps/s")
    print(f"MineNav-v0 (edges)   {mine:8.0f} steps/s   = {mine / pend:.2f}x Pendulum-v1  (target >= 0.8x)")


if __name__ == "__main__":
    main()
