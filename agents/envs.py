"""Env and vector-env construction for training: the wrappers a policy is trained through.

Used by ``agents.ppo`` (PPO) and ``agents.imitation`` (DAgger), so neither imports the other.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import gymnasium as gym

import mine_nav_env  # noqa: F401  (registers MineNav-v0)

from .pid import OracleFollower
from .residual import PIDResidual, ResidualConfig


class OracleLabels(gym.Wrapper):
    """Adds ``info["oracle_action"]``: the ground-truth oracle's action for the state just observed
    (a training-time label only; nothing that drives reads it). ``look_ahead``: its pursuit's, m."""

    def __init__(self, env: gym.Env, look_ahead: float = 5.0) -> None:
        super().__init__(env)
        self.oracle = OracleFollower(env, look_ahead=look_ahead)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.oracle.reset()
        info["oracle_action"] = self.oracle.act_info(obs, info)
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["oracle_action"] = self.oracle.act_info(obs, info)
        return obs, reward, terminated, truncated, info


def make_env_fn(
    scenario: Any,
    observation: str,
    seed: int,
    rank: int,
    residual: ResidualConfig | None = None,
    oracle_look_ahead: float | None = None,
    **kwargs: Any,
) -> Callable[[], gym.Env]:
    """A picklable env factory for SB3's vector envs (``residual``: wrapped in ``PIDResidual``;
    ``oracle_look_ahead``: the oracle's action in every info, ``OracleLabels``)."""

    def _init() -> gym.Env:
        from stable_baselines3.common.monitor import Monitor

        env = gym.make("MineNav-v0", scenario=scenario, observation=observation, **kwargs)
        if oracle_look_ahead is not None:
            env = OracleLabels(env, oracle_look_ahead)
        if residual is not None:
            env = PIDResidual(env, residual)
        env = Monitor(env, info_keywords=("success", "collision"))
        env.reset(seed=seed + rank)
        return env

    return _init


def make_vec_env(
    scenario: Any,
    observation: str,
    n_envs: int,
    seed: int,
    subprocess: bool = True,
    residual: ResidualConfig | None = None,
    oracle_look_ahead: float | None = None,
    **kwargs: Any,
) -> Any:
    """``n_envs`` envs from ``make_env_fn`` (env i seeded ``seed + i``), in subprocesses or in this one."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [make_env_fn(scenario, observation, seed, i, residual, oracle_look_ahead, **kwargs) for i in range(n_envs)]
    if subprocess and n_envs > 1:
        return SubprocVecEnv(fns, start_method="fork" if os.name == "posix" else "spawn")
    return DummyVecEnv(fns)
