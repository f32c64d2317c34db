"""PPO training throughput on MineNav against Pendulum-v1, measured in the same run.

The reference: stable-baselines3 PPO with the project's hyperparameters (``agents.ppo.PPOConfig``)
on Pendulum-v1 in 4 ``SubprocVecEnv`` workers, with ``VecNormalize``. MineNav (edges and scan)
runs the same PPO in 4 ``SubprocVecEnv`` workers (the old set-up) and with the native vector env
(``agents.envs.make_native_vec_env``: 16 loaders in the learner's process, or split 8 / 8 between
it and one worker process), n_steps 128 x 16 envs, batch 256, 5 epochs. Targets (issue 13):
native PPO on MineNav edges and on scan >= 3x Pendulum.

    python benchmarks/bench_train.py [--steps 40960]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import torch
from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

from agents.envs import make_native_vec_env
from agents.ppo import PPOConfig, make_model
from mine_nav_env import ENV_ID  # importing mine_nav_env registers the env


def _pendulum() -> gym.Env:
    return gym.make("Pendulum-v1")


def _minenav() -> gym.Env:
    return gym.make(ENV_ID, scenario="mixed", observation="edges")


def _scan() -> gym.Env:
    return gym.make(ENV_ID, scenario="mixed", observation="scan")


def steps_per_second(factory, steps: int, native: str | None = None, n_envs: int = 16, workers: int = 1) -> float:
    """PPO's steps/s: ``factory`` in 4 SubprocVecEnv workers, or ``native`` (an observation mode)
    with ``n_envs`` loaders over ``workers`` processes (n_steps 128, batch 256, 5 epochs)."""
    if native is None:
        cfg = PPOConfig()
        venv = VecNormalize(SubprocVecEnv([factory] * 4, start_method="fork"))
    else:
        cfg = PPOConfig(n_steps=128, batch_size=256, n_epochs=5)
        venv = VecNormalize(make_native_vec_env("mixed", native, n_envs, seed=0, workers=workers))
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
    print(f"PPO, {args.steps} steps")
    print(f"Pendulum-v1, 4 SubprocVecEnv workers         {pend:8.0f} steps/s   (the reference)")
    for name, factory in (("edges", _minenav), ("scan", _scan)):
        mine = steps_per_second(factory, args.steps)
        print(f"{ENV_ID} {name:5s}, 4 SubprocVecEnv workers    {mine:8.0f} steps/s   = {mine / pend:.2f}x")
    for name in ("edges", "scan"):
        for workers in (1, 2):
            mine = steps_per_second(None, args.steps, native=name, workers=workers)
            print(
                f"{ENV_ID} {name:5s}, native, 16 loaders, {workers} process{'es' if workers > 1 else '  '}"
                f" {mine:8.0f} steps/s   = {mine / pend:.2f}x  (target >= 3x)"
            )


if __name__ == "__main__":
    main()
