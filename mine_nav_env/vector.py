"""``MineNavVectorEnv``: N loaders stepped in one process, as ``gymnasium.make_vec("MineNav-v1", num_envs=N)``.

Each sub-env is a ``MineNavEnv`` with its own generator; the vector env checks all actions first
(a bad one raises ``ValueError`` naming its env index, before any env moves), then steps them in
turn and writes observations, rewards and flags into preallocated arrays.

Autoreset follows Gymnasium's ``AutoresetMode`` (``metadata["autoreset_mode"]``):

- ``NEXT_STEP`` (default, as ``SyncVectorEnv``): the step after a sub-env's episode ended resets
  it and returns its first observation, reward 0, both flags False and the reset's info;
- ``SAME_STEP``: the ending step resets at once and returns the new episode's first observation;
  the ended episode's last observation and info are in ``info["final_obs"]`` and
  ``info["final_info"]`` (what stable-baselines3's vector envs do; ``agents.envs.SB3VecEnv``).

``reset(seed=s)`` seeds sub-env i with ``s + i`` (a list gives each its own), so env by env the
observations, rewards and infos equal those of single ``MineNavEnv``s seeded the same way, and
a sub-env's later resets draw from its own generator, as a single env's do.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .env import MineNavEnv


class MineNavVectorEnv(VectorEnv):
    """``num_envs`` copies of ``MineNavEnv`` (same options, see its docstring), stepped in this process."""

    def __init__(
        self,
        num_envs: int,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **options: Any,
    ) -> None:
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            valid = [m.value for m in AutoresetMode if m is not AutoresetMode.DISABLED]
            raise ValueError(f"autoreset_mode: {autoreset_mode!r} is not valid; valid options: {valid}") from None
        if mode is AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode: 'Disabled' is not supported; valid options: ['NextStep', 'SameStep']")
        options.pop("max_episode_steps", None)  # the env truncates by its own time limit
        self.envs = [MineNavEnv(render_mode=render_mode, **options) for _ in range(num_envs)]
        first = self.envs[0]
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.metadata = {**first.metadata, "autoreset_mode": mode}
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._dict_obs = isinstance(self.single_observation_space, gym.spaces.Dict)
        self._observations = self._empty_obs()
        self._rewards = np.zeros(num_envs, dtype=np.float64)
        self._terminations = np.zeros(num_envs, dtype=np.bool_)
        self._truncations = np.zeros(num_envs, dtype=np.bool_)
        self._autoreset = np.zeros(num_envs, dtype=np.bool_)

    @property
    def config(self) -> Any:
        """The sub-envs' ``EnvConfig`` (they share one)."""
        return self.envs[0].config

    def _empty_obs(self) -> Any:
        if self._dict_obs:
            return {
                k: np.zeros((self.num_envs, *s.shape), dtype=s.dtype) for k, s in self.single_observation_space.items()
            }
        s = self.single_observation_space
        return np.zeros((self.num_envs, *s.shape), dtype=s.dtype)

    def _write_obs(self, i: int, obs: Any) -> None:
        if self._dict_obs:
            for k, v in obs.items():
                self._observations[k][i] = v
        else:
            self._observations[i] = obs

    def _copy_obs(self) -> Any:
        if self._dict_obs:
            return {k: v.copy() for k, v in self._observations.items()}
        return self._observations.copy()

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | Sequence[dict[str, Any] | None] | None = None,
    ) -> tuple[Any, dict[str, Any]]:
        """Reset every sub-env (``seed`` s seeds env i with s + i; a list seeds each its own;
        ``options`` are ``MineNavEnv.reset``'s, one mapping for all or a list, one per env)."""
        obs, env_infos = self.reset_envs(seed=seed, options=options)
        return obs, self._batch_infos(env_infos)

    def reset_envs(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | Sequence[dict[str, Any] | None] | None = None,
    ) -> tuple[Any, list[dict[str, Any]]]:
        """``reset`` with the infos unbatched, one dict per env."""
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: expected {self.num_envs} seeds, got {len(seeds)}")
        per_env = list(options) if isinstance(options, (list, tuple)) else [options] * self.num_envs
        if len(per_env) != self.num_envs:
            raise ValueError(f"options: expected {self.num_envs} mappings, got {len(per_env)}")
        infos = []
        for i, (env, s, o) in enumerate(zip(self.envs, seeds, per_env, strict=True)):
            obs, info = env.reset(seed=s, options=o)
            self._write_obs(i, obs)
            infos.append(info)
        self._autoreset[:] = False
        self._terminations[:] = False
        self._truncations[:] = False
        return self._copy_obs(), infos

    def _check_actions(self, actions: Any) -> np.ndarray:
        """All actions as (num_envs, 2) float64; a bad row raises ``ValueError`` naming its env."""
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"MineNavVectorEnv: actions must be numbers of shape ({self.num_envs}, 2)") from None
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"MineNavVectorEnv: actions must have shape ({self.num_envs}, 2), got {a.shape}")
        bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
        if len(bad):
            i = int(bad[0])
            raise ValueError(f"MineNavVectorEnv: the action of env {i} must be finite, got {a[i].tolist()}")
        return a

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        env_infos, finals = self._advance(actions)
        infos = self._batch_infos(env_infos)
        for i, (final_obs, final_info) in finals.items():  # as SyncVectorEnv adds them (rare)
            infos = self._add_info(infos, {"final_obs": final_obs, "final_info": final_info}, i)
        if self.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP:
            self._autoreset = self._terminations | self._truncations
        return self._copy_obs(), self._rewards.copy(), self._terminations.copy(), self._truncations.copy(), infos

    def _advance(self, actions: Any) -> tuple[list[dict[str, Any]], dict[int, tuple[Any, dict[str, Any]]]]:
        """Check the actions, then step (or, after an ended episode in NextStep mode, reset) every
        env, writing observations, rewards and flags. Returns the info that goes with each env's
        new observation, and for each env whose episode ended and was reset within this step
        (SameStep) the ended episode's last observation and info."""
        a = self._check_actions(actions)
        same_step = self.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
        env_infos: list[dict[str, Any]] = []
        finals: dict[int, tuple[Any, dict[str, Any]]] = {}
        for i, env in enumerate(self.envs):
            if self._autoreset[i]:  # NEXT_STEP only: the episode ended on the last step
                obs, info = env.reset()
                reward, terminated, truncated = 0.0, False, False
            else:
                obs, reward, terminated, truncated, info = env.step(a[i].astype(np.float32))
                if same_step and (terminated or truncated):
                    finals[i] = (obs, info)
                    obs, info = env.reset()
            self._write_obs(i, obs)
            self._rewards[i], self._terminations[i], self._truncations[i] = reward, terminated, truncated
            env_infos.append(info)
        return env_infos, finals

    def _batch_infos(self, env_infos: list[dict[str, Any]]) -> dict[str, Any]:
        """Gymnasium's batched info (``VectorEnv._add_info``'s layout, masks included) of one info
        per env with the same keys, a key at a time rather than an env at a time (the same
        result; ``_add_info`` one env and key at a time costs more than the step's own glue)."""
        first = env_infos[0]
        if any(info.keys() != first.keys() for info in env_infos):
            out: dict[str, Any] = {}
            for i, info in enumerate(env_infos):
                out = self._add_info(out, info, i)
            return out
        out = {}
        mask = np.ones(self.num_envs, dtype=np.bool_)
        for key, value in first.items():
            values = [info[key] for info in env_infos]
            if isinstance(value, dict):
                out[key] = self._batch_infos(values)
            elif type(value) in (int, float, bool) or isinstance(value, np.number):
                out[key] = np.array(values, dtype=type(value))
            elif isinstance(value, np.ndarray):
                out[key] = np.stack(values).astype(value.dtype, copy=False)
            else:
                array = np.empty(self.num_envs, dtype=object)
                array[:] = [None] * self.num_envs
                for i, v in enumerate(values):
                    array[i] = v
                out[key] = array
            out[f"_{key}"] = mask.copy()
        return out

    def step_envs(
        self, actions: Any
    ) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]], list[dict[str, Any] | None]]:
        """``SAME_STEP`` stepping with infos unbatched, one dict per env (stable-baselines3's ``VecEnv``
        wants a list; ``agents.envs.SB3VecEnv``): a finished env's info is the ended episode's last,
        with its last observation under ``final_obs``, and its ``reset_infos`` entry the new
        episode's first info (None for the others). Needs ``autoreset_mode="SameStep"``."""
        if self.metadata["autoreset_mode"] is not AutoresetMode.SAME_STEP:
            raise RuntimeError("step_envs needs autoreset_mode='SameStep'")
        env_infos, finals = self._advance(actions)
        infos = [
            {**finals[i][1], "final_obs": finals[i][0]} if i in finals else info for i, info in enumerate(env_infos)
        ]
        reset_infos = [info if i in finals else None for i, info in enumerate(env_infos)]
        return (
            self._copy_obs(),
            self._rewards.copy(),
            self._terminations.copy(),
            self._truncations.copy(),
            infos,
            reset_infos,
        )

    def render(self) -> tuple[Any, ...] | None:
        if self.render_mode is None:
            return None
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

    def __repr__(self) -> str:
        mode = self.metadata["autoreset_mode"].value
        return f"MineNavVectorEnv(num_envs={self.num_envs}, autoreset_mode={mode!r})"


__all__ = ["MineNavVectorEnv"]
