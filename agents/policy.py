"""Saved policies: write, load and drive them.

A saved policy is a directory (or the zip inside it) holding ``model.zip`` (the SB3 PPO),
``vecnormalize.pkl`` (the observation normalisation statistics) and ``meta.json`` (how it was
trained: the env ID, its interface options, its configs). ``load_policy`` refuses a policy of
another env version; ``LoadedPolicy.driver()`` gives a controller on raw env observations.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from mine_nav_common.atomic import write_text
from mine_nav_env import ENV_ID, EnvConfig

from .pid import PIDFollower, PIDGains
from .residual import ResidualAgent, ResidualConfig
from .symmetry import MirrorLatch, MirrorStraight, MirrorTurn

INTERFACE_OPTIONS = ("steering", "steering_time_constant", "branch", "scan_beams", "scan_state", "vehicle")
"""Env options a policy must be evaluated with as it was trained (``LoadedPolicy.env_options``):
what it observes, what its action means, and the machine it drives."""


class PolicyFileError(ValueError):
    """A saved policy is missing or unreadable."""


def save_policy(model: Any, vecnorm: Any, path: Path, meta: dict[str, Any]) -> Path:
    """Write ``model.zip``, ``vecnormalize.pkl`` and ``meta.json`` into directory ``path``."""
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    model.save(path / "model.zip")
    if vecnorm is not None:
        vecnorm.save(str(path / "vecnormalize.pkl"))
    write_text(path / "meta.json", json.dumps(meta, indent=1, default=str))
    return path


@dataclass
class LoadedPolicy:
    """A PPO policy with its normalisation, acting on raw env observations."""

    model: Any
    vecnormalize: VecNormalize | None
    """The training run's ``VecNormalize`` statistics (no env attached), or None."""
    meta: dict[str, Any]

    @property
    def observation(self) -> str:
        return str(self.meta.get("observation", "edges"))

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """The observation as the network saw it in training (``VecNormalize.normalize_obs``)."""
        return obs if self.vecnormalize is None else self.vecnormalize.normalize_obs(obs)

    @property
    def env_options(self) -> dict[str, Any]:
        """The env options that make the policy's interface, from its training run's
        ``env_kwargs`` (``INTERFACE_OPTIONS``: what it observes and what its action means)."""
        trained = (self.meta.get("ppo") or {}).get("env_kwargs") or {}
        return {k: v for k, v in trained.items() if k in INTERFACE_OPTIONS}

    @property
    def residual(self) -> ResidualConfig | None:
        """Set when the network is a residual on the PID follower (``agents.residual``)."""
        r = self.meta.get("residual")
        return ResidualConfig(**r) if r else None

    @property
    def mirror_turn(self) -> MirrorTurn:
        """The turn the policy was trained to see in a mirror (``PPOConfig.mirror_turn``)."""
        return MirrorTurn((self.meta.get("ppo") or {}).get("mirror_turn", "none"))

    @property
    def mirror_straight(self) -> MirrorStraight:
        """What its mirror does while the command is straight on (``PPOConfig.mirror_straight``)."""
        return MirrorStraight((self.meta.get("ppo") or {}).get("mirror_straight", "latch"))

    @property
    def mirror_margin(self) -> float:
        """How much roomier the other side must be before its open-side mirror changes hand (``PPOConfig.mirror_margin``)."""
        return float((self.meta.get("ppo") or {}).get("mirror_margin", 0.0))

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The network's deterministic output for its own observation (for a residual policy,
        the edges observation followed by the PID's action and memory; for a mirrored one, the
        observation as its mirror shows it: ``driver`` handles both)."""
        action, _ = self.model.predict(self.normalize(np.asarray(obs, dtype=np.float32)), deterministic=True)
        return np.asarray(action, dtype=np.float32)

    def driver(self) -> PolicyDriver:
        """A controller on raw env observations: ``reset()`` per episode, ``act(obs)`` per step."""
        return PolicyDriver(self)


class PolicyDriver:
    """Drives ``MineNav`` with a loaded policy, adding the PID follower when it is a residual."""

    def __init__(self, policy: LoadedPolicy) -> None:
        self.policy = policy
        mirror = policy.mirror_turn
        self.mirror = (
            None
            if mirror is MirrorTurn.NONE
            else MirrorLatch(mirror, policy.observation, policy.mirror_straight, policy.mirror_margin)
        )
        residual = policy.residual
        self.agent: ResidualAgent | None = None
        if residual is not None:
            env_cfg = EnvConfig.from_options(dict(policy.meta.get("ppo", {}).get("env_kwargs", {})))
            gains = policy.meta.get("pid_gains")  # the PID the residual was trained on
            self.agent = ResidualAgent(PIDFollower.for_config(env_cfg, PIDGains.from_saved(gains or {})), residual)

    def reset(self) -> None:
        if self.agent is not None:
            self.agent.reset()
        if self.mirror is not None:
            self.mirror.reset()

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.mirror is not None:
            return self.mirror.act(self.policy.act(self.mirror.show(obs)))
        if self.agent is None:
            return self.policy.act(obs)
        return self.agent.action(self.policy.act(self.agent.observe(obs)))


class MedianDriver:
    """Drives with several policies of one interface (seeds of a recipe): each step, the
    element-wise median of their actions. Where the members disagree about a branch, the median
    keeps the majority's choice; a mean would steer between the two ways, into the rock between."""

    def __init__(self, policies: list[LoadedPolicy]) -> None:
        self.drivers = [p.driver() for p in policies]

    def reset(self) -> None:
        for d in self.drivers:
            d.reset()

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.median([d.act(obs) for d in self.drivers], axis=0).astype(np.float32)


def load_policies(paths: str, env_id: str = ENV_ID) -> list[LoadedPolicy]:
    """The comma-separated policy directories of ``paths`` (``load_policy`` each), which must
    share their observation and interface options (``MedianDriver`` drives them together)."""
    names = paths.split(",")
    policies = [load_policy(p, env_id) for p in names]
    first = policies[0]
    for path, p in zip(names[1:], policies[1:], strict=True):
        if (p.observation, p.env_options) != (first.observation, first.env_options):
            raise ValueError(
                f"{path}: observes {p.observation!r} with {p.env_options}, where the first policy observes "
                f"{first.observation!r} with {first.env_options}: policies driven together must share their interface"
            )
    return policies


def load_policy(path: str | Path, env_id: str = ENV_ID) -> LoadedPolicy:
    """Load a policy directory (or its ``model.zip``) to act in ``env_id``; a missing or corrupt
    file, or a policy trained on another env ID, raises ``PolicyFileError``."""
    p = Path(path)
    directory = p.parent if p.suffix == ".zip" else p
    model_file = directory / "model.zip"
    if not model_file.is_file():
        raise PolicyFileError(f"{path}: no policy here (expected {model_file})")
    try:
        model = PPO.load(model_file, device="cpu")
    except (zipfile.BadZipFile, ValueError, KeyError, EOFError, RuntimeError, pickle.UnpicklingError) as exc:
        raise PolicyFileError(f"{model_file}: not a readable stable-baselines3 PPO model ({exc})") from None
    meta_file = directory / "meta.json"
    meta = json.loads(meta_file.read_text()) if meta_file.is_file() else {}
    trained_on = meta.get("env_id", "MineNav-v0")  # policies from before env IDs were recorded
    if trained_on != env_id:
        raise PolicyFileError(f"{directory}: this policy was trained on {trained_on}, not {env_id}")
    vecnormalize = None
    norm_file = directory / "vecnormalize.pkl"
    if norm_file.is_file():
        try:
            with norm_file.open("rb") as fh:
                vecnormalize = pickle.load(fh)  # VecNormalize.load would also want an env to wrap
        except (pickle.UnpicklingError, EOFError, AttributeError) as exc:
            raise PolicyFileError(f"{norm_file}: corrupt normalisation statistics ({exc})") from None
        if not isinstance(vecnormalize, VecNormalize):
            raise PolicyFileError(f"{norm_file}: not VecNormalize statistics (got {type(vecnormalize).__name__})")
    return LoadedPolicy(model, vecnormalize, meta)
