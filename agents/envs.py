"""Env and vector-env construction for training: the wrappers a policy is trained through.

Used by ``agents.ppo`` (PPO) and ``agents.imitation`` (DAgger), so neither imports the other.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from mine_nav_common.options import enum_value
from mine_nav_env import ENV_ID  # importing mine_nav_env registers the env
from mine_nav_env.vector import MineNavVectorEnv

from .oracle import OracleFollower
from .residual import PIDResidual, ResidualConfig
from .symmetry import CommandMirror, MirrorStraight, MirrorTurn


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


class VecEnvKind(StrEnum):
    """How training steps its envs."""

    NATIVE = "native"
    """``MineNavVectorEnv`` (``make_native_vec_env``): the loaders in this process, or split over
    ``workers`` processes, each through ``TrainingWrappers``."""
    SUBPROCESS = "subprocess"
    """SB3's ``SubprocVecEnv``: one process per env, each wrapped as ``make_env_fn`` says."""
    IN_PROCESS = "in_process"
    """SB3's ``DummyVecEnv``: the wrapped envs in this process, one after another."""


@dataclass(frozen=True)
class TrainingWrappers:
    """What a training env is wrapped in, innermost first."""

    oracle_look_ahead: float | None = None
    """The oracle's action in every info (``OracleLabels``), with this pursuit look-ahead, m; None: not."""
    residual: ResidualConfig | None = None
    """The PID follower's action plus a learned correction (``PIDResidual``); None: not."""
    mirror_turn: MirrorTurn = MirrorTurn.NONE
    """The policy sees this turn in a mirror (``agents.symmetry.CommandMirror``)."""
    mirror_start_up: float = 0.0
    """The probability that the mirror starts an episode up, 0-1."""
    mirror_straight: MirrorStraight = MirrorStraight.LATCH
    """What the mirror does while the command is straight on (``agents.symmetry.MirrorStraight``)."""
    mirror_margin: float = 0.0
    """How much roomier the other half of the scan must be before the open-side mirror changes hand (``MirrorLatch``)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "mirror_turn", enum_value(MirrorTurn, self.mirror_turn, "mirror_turn"))
        object.__setattr__(self, "mirror_straight", enum_value(MirrorStraight, self.mirror_straight, "mirror_straight"))
        if self.residual is not None and self.mirror_turn is not MirrorTurn.NONE:
            raise ValueError("mirror_turn needs a policy that drives alone, not a residual on the PID")

    def __bool__(self) -> bool:
        return self != TrainingWrappers()

    def wrap(self, env: gym.Env) -> gym.Env:
        if self.oracle_look_ahead is not None:
            env = OracleLabels(env, self.oracle_look_ahead)
        if self.residual is not None:
            env = PIDResidual(env, self.residual)
        if self.mirror_turn is not MirrorTurn.NONE:
            env = CommandMirror(env, self.mirror_turn, self.mirror_start_up, self.mirror_straight, self.mirror_margin)
        return env


def make_env_fn(
    scenario: Any,
    observation: str,
    seed: int,
    rank: int,
    wrappers: TrainingWrappers = TrainingWrappers(),
    **kwargs: Any,
) -> Callable[[], gym.Env]:
    """A picklable env factory for SB3's vector envs: ``wrappers`` then ``Monitor``."""

    def _init() -> gym.Env:
        from stable_baselines3.common.monitor import Monitor

        env = gym.make(ENV_ID, scenario=scenario, observation=observation, **kwargs)
        env = Monitor(wrappers.wrap(env), info_keywords=("success", "collision"))
        env.reset(seed=seed + rank)
        return env

    return _init


def make_vec_env(
    scenario: Any,
    observation: str,
    n_envs: int,
    seed: int,
    subprocess: bool = True,
    wrappers: TrainingWrappers = TrainingWrappers(),
    **kwargs: Any,
) -> Any:
    """``n_envs`` envs from ``make_env_fn`` (env i seeded ``seed + i``), in subprocesses or in this one."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [make_env_fn(scenario, observation, seed, i, wrappers, **kwargs) for i in range(n_envs)]
    if subprocess and n_envs > 1:
        return SubprocVecEnv(fns, start_method="fork" if os.name == "posix" else "spawn")
    return DummyVecEnv(fns)


class SB3VecEnv(VecEnv):
    """stable-baselines3's ``VecEnv`` over a ``MineNavVectorEnv`` in ``SameStep`` mode (N loaders in
    this process). As SB3's vector envs do, a finished env is reset within the step: its info is
    the ended episode's last, with ``terminal_observation`` and ``TimeLimit.truncated``, and the
    new episode's first info is in ``reset_infos``. Wrap in ``VecMonitor`` for episode statistics.
    """

    def __init__(self, venv: MineNavVectorEnv) -> None:
        if venv.metadata["autoreset_mode"].value != "SameStep":
            raise ValueError("SB3VecEnv needs a MineNavVectorEnv with autoreset_mode='SameStep'")
        self.venv = venv  # before the base class, which reads the sub-envs' render_mode
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> Any:
        obs, self.reset_infos = self.venv.reset_envs(seed=self._seeds, options=[o or None for o in self._options])
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[Any, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        obs, rewards, terminated, truncated, infos, reset_infos = self.venv.step_envs(self._actions)
        dones = terminated | truncated
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = infos[i].pop("final_obs")
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            self.reset_infos[i] = reset_infos[i]
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> list[np.ndarray]:
        return list(self.venv.call("render"))

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        values = self.venv.get_attr(attr_name)
        return [values[i] for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        values = list(self.venv.get_attr(attr_name))
        for i in self._get_indices(indices):
            values[i] = value
        self.venv.set_attr(attr_name, values)

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any) -> list[Any]:
        return self.venv.call_envs(list(self._get_indices(indices)), method_name, *method_args, **method_kwargs)

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        from stable_baselines3.common.env_util import is_wrapped

        wrapped = is_wrapped(self.venv.envs[0], wrapper_class)  # every sub-env is wrapped alike
        return [wrapped for _ in self._get_indices(indices)]


def make_native_vec_env(
    scenario: Any,
    observation: str,
    n_envs: int,
    seed: int,
    workers: int = 1,
    wrappers: TrainingWrappers = TrainingWrappers(),
    **kwargs: Any,
) -> Any:
    """``n_envs`` loaders (``MineNavVectorEnv``, split over ``workers`` processes, this one the
    first), each through ``wrappers``, as an SB3 ``VecEnv`` with episode statistics
    (``VecMonitor``: success and collision too); env i seeded ``seed + i``."""
    from stable_baselines3.common.vec_env import VecMonitor

    venv = MineNavVectorEnv(
        n_envs,
        workers=workers,
        env_wrapper=wrappers.wrap if wrappers else None,
        autoreset_mode="SameStep",
        scenario=scenario,
        observation=observation,
        **kwargs,
    )
    sb3 = SB3VecEnv(venv)
    sb3.seed(seed)
    return VecMonitor(sb3, info_keywords=("success", "collision"))


def make_training_vec_env(
    kind: VecEnvKind,
    scenario: Any,
    observation: str,
    n_envs: int,
    seed: int,
    workers: int = 1,
    wrappers: TrainingWrappers = TrainingWrappers(),
    **kwargs: Any,
) -> Any:
    """``n_envs`` training envs (env i seeded ``seed + i``, through ``wrappers``) stepped as
    ``kind`` says: ``make_native_vec_env`` (over ``workers`` processes) or ``make_vec_env``."""
    if kind is VecEnvKind.NATIVE:
        return make_native_vec_env(scenario, observation, n_envs, seed, workers, wrappers, **kwargs)
    subprocess = kind is VecEnvKind.SUBPROCESS
    return make_vec_env(scenario, observation, n_envs, seed, subprocess, wrappers, **kwargs)
