"""Residual policy learning on the PID follower (Silver et al. 2018; Johannink et al. 2019).

The learned policy outputs a correction that is added to the PID's action,
``action = clip(pid(obs) + scale * residual, -1, 1)``, and it observes the ``edges``
observation followed by the PID's action and its memory (``PIDFollower.memory``). A zero
residual is the PID itself. ``agents.imitation`` fits the residual to the oracle's corrections
by DAgger before PPO fine-tunes it; without that, PPO starts from exactly the PID. The PID runs
on the observation alone, as everywhere else in ``agents``: the edges, so its junction turns
without a branch wall in view are its dead-reckoned plan (``agents.pid.EDGES_ONLY``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mine_nav_common.layout import Field, Layout
from mine_nav_common.options import in_range, positive
from mine_nav_env import BRANCH_LAYOUT, EDGE_LAYOUT

from .pid import EDGES_ONLY, MEMORY_LAYOUT, PIDFollower

RESIDUAL_LAYOUT = (
    EDGE_LAYOUT + Layout([Field("pid_action", -1, 1, "the PID's action for this observation", size=2)]) + MEMORY_LAYOUT
)
"""``PIDResidual``'s observation: the edges observation, the PID's action, the PID's memory; from
``MineNav-v2`` on, the commanded branch after them (``RESIDUAL_BRANCH_LAYOUT``), so that the
other fields keep their places."""

RESIDUAL_BRANCH_LAYOUT = RESIDUAL_LAYOUT + BRANCH_LAYOUT
"""``PIDResidual``'s observation on an env whose ``edges`` carry the commanded branch (v2)."""


@dataclass(frozen=True)
class ResidualConfig:
    """How far the policy may move the PID's action."""

    scale: float = 0.5
    """The residual in [-1, 1] is multiplied by this before it is added to the PID's action (action units)."""
    log_std: float = -1.0
    """Initial log standard deviation of the residual's exploration noise (residual units)."""
    critic_warmup_steps: int = 20_000
    """Env steps at the start during which only the critic learns (the residual stays zero);
    without DAgger only: after DAgger, ``DaggerConfig.critic_warmup_steps`` applies."""

    def __post_init__(self) -> None:
        positive(self, "scale")
        positive(self, "critic_warmup_steps", allow_zero=True)
        in_range(self, "log_std", -5.0, 1.0)


class ResidualAgent:
    """The PID and the residual's arithmetic: ``observe`` each observation, then turn a residual into an action."""

    def __init__(self, pid: PIDFollower, config: ResidualConfig) -> None:
        self.pid, self.scale = pid, config.scale
        self._pid_action = np.zeros(2, dtype=np.float32)

    def reset(self) -> None:
        self.pid.reset()

    def observe(self, obs: np.ndarray) -> np.ndarray:
        """The policy's observation: the edges observation's ``EDGE_LAYOUT`` part, the PID's action for
        it, the PID's memory, then the rest of the observation (the commanded branch, v2)."""
        self._pid_action = self.pid.act(obs)
        n = EDGE_LAYOUT.size
        return np.concatenate([obs[:n], self._pid_action, self.pid.memory(), obs[n:]]).astype(np.float32)

    def action(self, residual: np.ndarray) -> np.ndarray:
        """The env action for a residual, given the last observation."""
        return np.clip(self._pid_action + self.scale * np.asarray(residual, dtype=np.float32), -1.0, 1.0)


class PIDResidual(gym.Wrapper):
    """``MineNav`` (``edges``) seen through the PID follower.

    Observation: ``Box(-inf, inf, (n,))``, laid out as ``RESIDUAL_LAYOUT`` (v0, v1) or
    ``RESIDUAL_BRANCH_LAYOUT`` (v2): the edges values, the PID's action, the PID's memory
    (``PIDFollower.memory``), then the commanded branch (v2).
    Action: ``Box(-1, 1, (2,))``, the residual; the env receives
    ``clip(pid_action + scale * residual, -1, 1)``. A non-finite residual raises ``ValueError``
    from the env, with its state untouched.
    """

    def __init__(self, env: gym.Env, config: ResidualConfig | None = None) -> None:
        super().__init__(env)
        cfg = env.unwrapped.config
        if cfg.observation.value != "edges":
            raise ValueError(f"PIDResidual needs observation='edges', got {cfg.observation.value!r}")
        self.agent = ResidualAgent(PIDFollower.for_config(cfg, EDGES_ONLY), config or ResidualConfig())
        layout = RESIDUAL_BRANCH_LAYOUT if cfg.branch else RESIDUAL_LAYOUT
        self.observation_space = spaces.Box(-np.inf, np.inf, (layout.size,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.agent.reset()
        return self.agent.observe(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        residual = np.asarray(action, dtype=np.float32)
        if residual.shape != (2,):
            raise ValueError(f"PIDResidual: the residual must have shape (2,), got shape {residual.shape}")
        obs, reward, terminated, truncated, info = self.env.step(self.agent.action(residual))
        return self.agent.observe(obs), reward, terminated, truncated, info
