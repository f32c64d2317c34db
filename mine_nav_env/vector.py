"""``MineNavVectorEnv``: N loaders in one or more processes, as ``gymnasium.make_vec(ENV_ID, num_envs=N)``.

Each sub-env is a ``MineNavEnv`` with its own generator; the vector env checks all actions first
(a bad one raises ``ValueError`` naming its env index, before any env moves), then steps them and
writes observations, rewards and flags into preallocated arrays. With ``workers=W`` the envs are
split into W contiguous blocks: the first is stepped in this process, each other one in a worker
process of its own, all at the same time (a pipe carries one message per block and step, not one
per env as ``SubprocVecEnv``'s do). Results do not depend on ``workers``.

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

import multiprocessing
import os
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .env import MineNavEnv

_Finals = dict[int, tuple[Any, dict[str, Any]]]
EnvWrapper = Callable[[gym.Env], gym.Env]


class _EnvBlock:
    """A contiguous block of sub-envs and their autoreset flags: what one process steps."""

    def __init__(
        self, num_envs: int, same_step: bool, render_mode: str | None, wrapper: EnvWrapper | None, options: dict
    ) -> None:
        self.envs: list[gym.Env] = [MineNavEnv(render_mode=render_mode, **options) for _ in range(num_envs)]
        if wrapper is not None:
            self.envs = [wrapper(env) for env in self.envs]
        self.same_step = same_step
        self.autoreset = np.zeros(num_envs, dtype=np.bool_)

    def reset(self, seeds: list[int | None], options: list[dict[str, Any] | None]) -> tuple[list[Any], list[dict]]:
        results = [env.reset(seed=s, options=o) for env, s, o in zip(self.envs, seeds, options, strict=True)]
        self.autoreset[:] = False
        return [r[0] for r in results], [r[1] for r in results]

    def advance(self, actions: np.ndarray) -> tuple[list[Any], np.ndarray, np.ndarray, np.ndarray, list[dict], _Finals]:
        """Step (or, after an ended episode in NextStep mode, reset) every env of the block: the
        new observations, rewards, flags, the infos that go with the observations, and for each
        env whose episode ended and was reset within this step (SameStep) the ended episode's
        last observation and info."""
        n = len(self.envs)
        obs_list: list[Any] = []
        rewards = np.zeros(n, dtype=np.float64)
        terminations = np.zeros(n, dtype=np.bool_)
        truncations = np.zeros(n, dtype=np.bool_)
        infos: list[dict[str, Any]] = []
        finals: _Finals = {}
        for i, env in enumerate(self.envs):
            if self.autoreset[i]:  # NEXT_STEP only: the episode ended on the last step
                obs, info = env.reset()
            else:
                obs, rewards[i], terminations[i], truncations[i], info = env.step(actions[i].astype(np.float32))
                if self.same_step and (terminations[i] or truncations[i]):
                    finals[i] = (obs, info)
                    obs, info = env.reset()
            obs_list.append(obs)
            infos.append(info)
        if not self.same_step:
            self.autoreset = terminations | truncations
        return obs_list, rewards, terminations, truncations, infos, finals

    def call(self, name: str, args: tuple, kwargs: dict[str, Any], chosen: Sequence[bool]) -> list[Any]:
        values = [env.get_wrapper_attr(name) if c else None for env, c in zip(self.envs, chosen, strict=True)]
        return [v(*args, **kwargs) if c and callable(v) else v for v, c in zip(values, chosen, strict=True)]

    def set_attr(self, name: str, values: list[Any]) -> None:
        for env, value in zip(self.envs, values, strict=True):
            env.set_wrapper_attr(name, value)

    def close(self) -> None:
        for env in self.envs:
            env.close()


class _LocalBlock:
    """A block in this process behind the same send/recv interface as a worker's: the command runs
    at ``recv``, so it overlaps with the workers' commands sent before."""

    def __init__(self, block: _EnvBlock) -> None:
        self.block = block
        self._pending: tuple[str, tuple] | None = None

    def send(self, command: str, *args: Any) -> None:
        self._pending = (command, args)

    def recv(self) -> Any:
        command, args = self._pending
        self._pending = None
        return getattr(self.block, command)(*args)

    def close(self) -> None:
        self.block.close()


def _serve(conn: Connection, *block_args: Any) -> None:
    """A worker process: runs its block's commands until told to close."""
    block = _EnvBlock(*block_args)
    while True:
        command, args = conn.recv()
        if command == "close":
            block.close()
            conn.close()
            return
        try:
            conn.send((True, getattr(block, command)(*args)))
        except Exception as error:  # handed to the parent, which raises it
            conn.send((False, error))


class _WorkerBlock:
    """A block in a worker process (``_serve``), commanded over a pipe."""

    def __init__(self, *block_args: Any) -> None:
        context = multiprocessing.get_context("fork" if os.name == "posix" else "spawn")
        self._conn, child = context.Pipe()
        self._process = context.Process(target=_serve, args=(child, *block_args), daemon=True)
        self._process.start()
        child.close()

    def send(self, command: str, *args: Any) -> None:
        self._conn.send((command, args))

    def recv(self) -> Any:
        ok, result = self._conn.recv()
        if not ok:
            raise result
        return result

    def close(self) -> None:
        try:
            self._conn.send(("close", ()))
        except (BrokenPipeError, OSError):
            pass
        self._process.join(timeout=5)
        if self._process.is_alive():
            self._process.terminate()
        self._conn.close()


class MineNavVectorEnv(VectorEnv):
    """``num_envs`` copies of ``MineNavEnv`` (same options, see its docstring), stepped in this
    process, or with ``workers`` > 1 split over this process and ``workers`` - 1 worker processes.
    ``env_wrapper(env)``, if given, wraps each sub-env (as ``make_vec``'s ``wrappers`` do for
    ``SyncVectorEnv``, which it refuses for a vector entry point: construct the class directly).
    ``envs`` are the sub-envs in this process (all of them with one worker); ``call``,
    ``get_attr`` and ``set_attr`` reach every sub-env, as ``SyncVectorEnv``'s do."""

    def __init__(
        self,
        num_envs: int,
        *,
        workers: int = 1,
        env_wrapper: EnvWrapper | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **options: Any,
    ) -> None:
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if not isinstance(workers, int) or isinstance(workers, bool) or not 1 <= workers <= num_envs:
            raise ValueError(f"workers must be an integer in [1, num_envs={num_envs}], got {workers!r}")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            valid = [m.value for m in AutoresetMode if m is not AutoresetMode.DISABLED]
            raise ValueError(f"autoreset_mode: {autoreset_mode!r} is not valid; valid options: {valid}") from None
        if mode is AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode: 'Disabled' is not supported; valid options: ['NextStep', 'SameStep']")
        options.pop("max_episode_steps", None)  # the env truncates by its own time limit
        same_step = mode is AutoresetMode.SAME_STEP
        sizes = [len(b) for b in np.array_split(np.arange(num_envs), workers)]
        local = _EnvBlock(sizes[0], same_step, render_mode, env_wrapper, options)  # first: bad options raise here
        self.envs = local.envs
        self._blocks: list[_LocalBlock | _WorkerBlock] = [_LocalBlock(local)]
        self._blocks += [_WorkerBlock(n, same_step, render_mode, env_wrapper, options) for n in sizes[1:]]
        self._slices = [slice(a, a + n) for a, n in zip(np.cumsum([0, *sizes[:-1]]).tolist(), sizes, strict=True)]
        first = self.envs[0]
        self.num_envs = num_envs
        self.workers = workers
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

    @property
    def config(self) -> Any:
        """The sub-envs' ``EnvConfig`` (they share one)."""
        return self.envs[0].unwrapped.config

    def _empty_obs(self) -> Any:
        if self._dict_obs:
            return {
                k: np.zeros((self.num_envs, *s.shape), dtype=s.dtype) for k, s in self.single_observation_space.items()
            }
        s = self.single_observation_space
        return np.zeros((self.num_envs, *s.shape), dtype=s.dtype)

    def _write_obs(self, where: slice, obs: list[Any]) -> None:
        if self._dict_obs:
            for k, v in self._observations.items():
                v[where] = [o[k] for o in obs]
        else:
            self._observations[where] = obs

    def _copy_obs(self) -> Any:
        if self._dict_obs:
            return {k: v.copy() for k, v in self._observations.items()}
        return self._observations.copy()

    def _run(self, command: str, *per_block: list[Any], shared: tuple = ()) -> list[Any]:
        """Run ``command`` on every block at once with ``shared``, then its slice of each
        ``per_block`` sequence. Every block answers before an error of one is raised (the pipes stay
        in step)."""
        for block, where in zip(self._blocks, self._slices, strict=True):
            block.send(command, *shared, *[p[where] for p in per_block])
        results, error = [], None
        for block in self._blocks:
            try:
                results.append(block.recv())
            except Exception as e:
                error = error or e
        if error is not None:
            raise error
        return results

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
        infos: list[dict[str, Any]] = []
        for where, (obs, block_infos) in zip(self._slices, self._run("reset", seeds, per_env), strict=True):
            self._write_obs(where, obs)
            infos += block_infos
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
        return self._copy_obs(), self._rewards.copy(), self._terminations.copy(), self._truncations.copy(), infos

    def _advance(self, actions: Any) -> tuple[list[dict[str, Any]], _Finals]:
        """Check the actions, then advance every block (``_EnvBlock.advance``), writing
        observations, rewards and flags. Returns each env's info and the ended episodes' finals."""
        a = self._check_actions(actions)
        env_infos: list[dict[str, Any]] = []
        finals: _Finals = {}
        for where, result in zip(self._slices, self._run("advance", a), strict=True):
            obs, rewards, terminations, truncations, infos, block_finals = result
            self._write_obs(where, obs)
            self._rewards[where], self._terminations[where], self._truncations[where] = (
                rewards,
                terminations,
                truncations,
            )
            env_infos += infos
            finals.update({where.start + i: f for i, f in block_finals.items()})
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

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method ``name`` of every sub-env with these arguments (an attribute's value if it is
        not callable), wherever it runs; a tuple, one result per env."""
        return tuple(self.call_envs(range(self.num_envs), name, *args, **kwargs))

    def call_envs(self, indices: Sequence[int], name: str, *args: Any, **kwargs: Any) -> list[Any]:
        """``call`` on the sub-envs ``indices`` only, one result per index."""
        chosen = np.zeros(self.num_envs, dtype=np.bool_)
        chosen[list(indices)] = True
        results = [r for block in self._run("call", chosen.tolist(), shared=(name, args, kwargs)) for r in block]
        return [results[i] for i in indices]

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Attribute ``name`` of every sub-env."""
        return self.call(name)

    def set_attr(self, name: str, values: list[Any] | tuple[Any, ...] | Any) -> None:
        """Set attribute ``name`` of every sub-env: a list or tuple gives one value per env."""
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"set_attr: expected {self.num_envs} values, got {len(values)}")
        self._run("set_attr", list(values), shared=(name,))

    def render(self) -> tuple[Any, ...] | None:
        if self.render_mode is None:
            return None
        return self.call("render")

    def close_extras(self, **kwargs: Any) -> None:
        for block in self._blocks:
            block.close()

    def __repr__(self) -> str:
        mode = self.metadata["autoreset_mode"].value
        return f"MineNavVectorEnv(num_envs={self.num_envs}, workers={self.workers}, autoreset_mode={mode!r})"


__all__ = ["MineNavVectorEnv"]
