"""PPO training throughput on MineNav against Pendulum-v1, measured in the same run.

The reference: stable-baselines3 PPO with the project's hyperparameters (``agents.ppo.PPOConfig``)
on Pendulum-v1 in 4 ``SubprocVecEnv`` workers, with ``VecNormalize``. MineNav (edges and scan)
runs the same PPO in 4 ``SubprocVecEnv`` workers (the old set-up) and with the native vector env
(``agents.envs.make_native_vec_env``: 16 loaders in the learner's process, or split 8 / 8 between
it and one worker process), n_steps 128 x 16 envs, batch 256, 5 epochs, and with batches of 1024;
and the set-up ``train.py --policy scratch`` trains with (``mine_nav_tools.training``'s
``train_kwargs``: 16 native loaders on its training families and env options, n_steps 256, batch
512, gSDE; the mirrors left out). Targets (issue 13): native PPO on MineNav edges and on scan >= 3x
Pendulum.

The ceiling: the same PPO on a vector env that costs nothing (constant observations of the same
shapes, episodes that never end), which is what PPO itself costs per step.

``--levers`` measures, for the scan recipes, what SB3 users can turn against each one's own
ceiling: the learner's torch threads, the native split of the loaders over both cores, the
rollout (n_steps x envs) against the batch size, and (``--start DIR``, a saved policy of that
recipe, e.g. ``models/scan``) training that goes on from a policy that drives, whose long
episodes reset less often than a new policy's, as in the bulk of a run.

    python benchmarks/bench_train.py [--steps 40960] [--recipes] [--levers [--start models/scan]]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.vec_env import SubprocVecEnv, VecEnv, VecNormalize

from agents.envs import make_native_vec_env
from agents.ppo import PPOConfig, make_model
from mine_nav_env import ENV_ID  # importing mine_nav_env registers the env
from mine_nav_tools.training import parse, train_kwargs


class FreeVecEnv(VecEnv):
    """A vector env that costs nothing: constant observations of MineNav's shapes, no episode end."""

    def __init__(self, n_envs: int, observation_space: gym.spaces.Box, action_space: gym.spaces.Box) -> None:
        super().__init__(n_envs, observation_space, action_space)
        self._obs = np.zeros((n_envs, *observation_space.shape), dtype=observation_space.dtype)
        self._infos = [{} for _ in range(n_envs)]

    def reset(self) -> np.ndarray:
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        pass

    def step_wait(self) -> tuple:
        n = self.num_envs
        return self._obs.copy(), np.zeros(n, np.float32), np.zeros(n, np.bool_), self._infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> list:
        return [None] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        pass

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list:
        return []

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(list(self._get_indices(indices)))


def rate(venv: VecEnv, cfg: PPOConfig, steps: int, start: Path | None = None) -> float:
    """PPO's steps/s on ``venv`` (wrapped in ``VecNormalize``) after a warm-up; from the policy and
    the normalisation statistics saved in ``start`` if given."""
    venv = VecNormalize(venv) if start is None else VecNormalize.load(str(start / "vecnormalize.pkl"), venv)
    model = make_model(venv, cfg, seed=0)
    if start is not None:
        model.set_parameters(str(start / "model.zip"))
    model.learn(4 * cfg.n_steps)  # warm-up: worker start, numba caches
    t = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    result = steps / (time.perf_counter() - t)
    venv.close()
    return result


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=40_960)
    ap.add_argument("--recipes", action="store_true", help="only the shipped recipes against their ceiling")
    ap.add_argument("--levers", action="store_true", help="the scan recipes' levers against their ceilings")
    ap.add_argument("--start", type=Path, help="--levers: also go on from this saved policy of the CNN recipe")
    args = ap.parse_args()
    torch.set_num_threads(1)
    if args.levers:
        levers(args.steps, args.start)
        return
    if args.recipes:
        recipes(args.steps)
        return
    pend = rate(SubprocVecEnv([lambda: gym.make("Pendulum-v1")] * 4, start_method="fork"), PPOConfig(), args.steps)
    print(f"PPO, {args.steps} steps")
    print(f"Pendulum-v1, 4 SubprocVecEnv workers                  {pend:8.0f} steps/s   (the reference)")
    for name in ("edges", "scan"):
        factory = lambda name=name: gym.make(ENV_ID, scenario="mixed", observation=name)  # noqa: E731
        mine = rate(SubprocVecEnv([factory] * 4, start_method="fork"), PPOConfig(), args.steps)
        print(f"{ENV_ID} {name:5s}, 4 SubprocVecEnv workers             {mine:8.0f} steps/s   = {mine / pend:.2f}x")
    for batch in (256, 1024):
        cfg = PPOConfig(n_steps=128, batch_size=batch, n_epochs=5)
        for name in ("edges", "scan"):
            for workers in (1, 2):
                venv = make_native_vec_env("mixed", name, 16, seed=0, workers=workers)
                mine = rate(venv, cfg, args.steps)
                print(
                    f"{ENV_ID} {name:5s}, native, 16 loaders, {workers} proc., batch {batch:4d}"
                    f" {mine:8.0f} steps/s   = {mine / pend:.2f}x  (target >= 3x)"
                )
            env = gym.make(ENV_ID, observation=name)
            free = rate(FreeVecEnv(16, env.observation_space, env.action_space), cfg, args.steps)
            print(
                f"  PPO alone, a free env of {name:5s}' shapes, batch {batch:4d}"
                f" {free:8.0f} steps/s   = {free / pend:.2f}x  (the ceiling)"
            )
    recipes(args.steps, pend)


def recipe(observation: str, extra: list[str]) -> dict:
    """``train.py --policy scratch``'s training arguments for ``observation`` and ``extra`` options."""
    argv = ["--policy", "scratch", "--observation", observation, *extra]
    return train_kwargs(parse(argv), observation, 0, Path("."), "scratch")


def against_ceiling(
    run: dict, observation: str, cfg: PPOConfig, steps: int, workers: int = 1, start: Path | None = None
) -> tuple[float, float]:
    """(steps/s of ``run``'s set-up with ``cfg``, steps/s of the same PPO on a free env of its spaces)."""
    venv = make_native_vec_env(
        run["scenario"], observation, run["n_envs"], seed=0, workers=workers, **cfg.training_env_kwargs()
    )
    space, actions = venv.observation_space, venv.action_space
    return rate(venv, cfg, steps, start), rate(FreeVecEnv(run["n_envs"], space, actions), cfg, steps)


def recipes(steps: int, pend: float | None = None) -> None:
    """What ``train.py --policy scratch`` trains with (bar the mirror wrapper; scan also with the CNN
    encoder, ``models/scan``'s recipe), against the same PPO on a free vector env of its spaces and
    settings: the fraction of SB3's ceiling (issue 43)."""
    for name, extra in (("edges", []), ("scan", []), ("scan", ["--ppo-encoder", "cnn"])):
        run = recipe(name, extra)
        mine, free = against_ceiling(run, name, run["config"], steps)
        versus = f"   = {mine / pend:.2f}x Pendulum" if pend else ""
        label = f"{name} {' '.join(extra)}".strip()
        print(
            f"{ENV_ID} {label:26s} train.py --policy scratch's set-up {mine:6.0f} steps/s{versus};"
            f" PPO alone on a free env {free:6.0f}: {mine / free:.2f} of the ceiling  (target >= 0.75)"
        )


def levers(steps: int, start: Path | None) -> None:
    """Each lever on the scan recipes, as steps/s, against the default set-up and against the same
    PPO on a free env of the same settings (issue 43)."""
    for extra in ([], ["--ppo-encoder", "cnn"]):
        run = recipe("scan", extra)
        base = run["config"]
        rows = [
            ("default: 1 torch thread, 1 process", base, 1, 1, None),
            ("2 torch threads in the learner", base, 2, 1, None),
            ("loaders split over 2 processes", base, 1, 2, None),
            ("both of the above", base, 2, 2, None),
            (f"batch {4 * base.batch_size}", replace(base, batch_size=4 * base.batch_size), 1, 1, None),
            (f"n_steps {2 * base.n_steps}, batch {2 * base.batch_size}",
             replace(base, n_steps=2 * base.n_steps, batch_size=2 * base.batch_size), 1, 1, None),
        ]  # fmt: skip
        if start is not None and extra:
            rows += [(f"from {start}", base, 1, 1, start), (f"from {start}, 2 processes", base, 1, 2, start)]
        label = f"scan {' '.join(extra)}".strip()
        print(f"\n{ENV_ID} {label}: train.py --policy scratch's set-up, {steps} steps a row")
        reference = None
        for name, cfg, threads, workers, policy in rows:
            torch.set_num_threads(threads)
            mine, free = against_ceiling(run, "scan", cfg, steps, workers, policy)
            reference = reference or mine
            print(
                f"  {name:44s} {mine:6.0f} steps/s = {mine / reference:.2f}x the default;"
                f" free env {free:6.0f}: {mine / free:.2f} of its ceiling  (target >= 0.75)"
            )
        torch.set_num_threads(1)


if __name__ == "__main__":
    main()
