"""PPO policies (stable-baselines3) for ``MineNav-v0``: hyperparameters, training, save and load.

A saved policy is a directory (or the zip inside it) holding ``model.zip`` (the SB3 PPO) and
``vecnormalize.pkl`` (observation/reward normalisation statistics) plus ``meta.json``.
"""

from __future__ import annotations

import json
import os
import signal
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from mine_nav_env import EnvConfig  # importing mine_nav_env registers MineNav-v0

from . import imitation
from .imitation import CriticWarmup, DaggerConfig
from .pid import PIDFollower, PIDGains
from .residual import PIDResidual, ResidualAgent, ResidualConfig


@dataclass(frozen=True)
class PPOConfig:
    """All PPO hyperparameters in one place (SB3 names)."""

    learning_rate: float = 1e-4
    """Small: PPO fine-tunes an actor already fitted to the PID (``agents.imitation``)."""
    n_steps: int = 512
    """Steps per env per update."""
    batch_size: int = 256
    n_epochs: int = 5
    gamma: float = 0.995
    """A horizon of about 20 s: a turn taken too fast ends in a collision seconds later."""
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    net_arch: tuple[int, ...] = (64, 64)
    log_std_init: float = -0.5
    normalize_obs: bool = True
    normalize_reward: bool = True
    env_kwargs: dict[str, Any] = field(default_factory=dict)

    def policy_kwargs(self) -> dict[str, Any]:
        return {"net_arch": list(self.net_arch), "log_std_init": self.log_std_init}


class PolicyFileError(ValueError):
    """A saved policy is missing or unreadable."""


def make_env_fn(
    scenario: Any,
    observation: str,
    seed: int,
    rank: int,
    residual: ResidualConfig | None = None,
    oracle_look_ahead: float | None = None,
    **kwargs: Any,
):
    """A picklable env factory for SB3's vector envs (``residual``: wrapped in ``PIDResidual``;
    ``oracle_look_ahead``: the oracle's action in every info, ``imitation.OracleLabels``)."""

    def _init() -> gym.Env:
        from stable_baselines3.common.monitor import Monitor

        env = gym.make("MineNav-v0", scenario=scenario, observation=observation, **kwargs)
        if oracle_look_ahead is not None:
            env = imitation.OracleLabels(env, oracle_look_ahead)
        if residual is not None:
            env = PIDResidual(env, residual)
        env = Monitor(env, info_keywords=("success", "collision"))
        env.reset(seed=seed + rank)
        return env

    return _init


def make_model(venv: Any, config: PPOConfig, seed: int, tensorboard_log: str | None = None) -> Any:
    """An SB3 PPO with the MLP policy and these hyperparameters, on the CPU."""
    from stable_baselines3 import PPO

    c = config
    return PPO(
        "MlpPolicy",
        venv,
        learning_rate=c.learning_rate,
        n_steps=c.n_steps,
        batch_size=c.batch_size,
        n_epochs=c.n_epochs,
        gamma=c.gamma,
        gae_lambda=c.gae_lambda,
        clip_range=c.clip_range,
        ent_coef=c.ent_coef,
        vf_coef=c.vf_coef,
        max_grad_norm=c.max_grad_norm,
        policy_kwargs=c.policy_kwargs(),
        seed=seed,
        device="cpu",
        verbose=0,
        tensorboard_log=tensorboard_log,
    )


def make_vec_env(
    scenario: Any,
    observation: str,
    n_envs: int,
    seed: int,
    subprocess: bool = True,
    residual: ResidualConfig | None = None,
    oracle_look_ahead: float | None = None,
    **kwargs: Any,
):
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [make_env_fn(scenario, observation, seed, i, residual, oracle_look_ahead, **kwargs) for i in range(n_envs)]
    if subprocess and n_envs > 1:
        return SubprocVecEnv(fns, start_method="fork" if os.name == "posix" else "spawn")
    return DummyVecEnv(fns)


def save_policy(model: Any, vecnorm: Any, path: Path, meta: dict[str, Any]) -> Path:
    """Write ``model.zip``, ``vecnormalize.pkl`` and ``meta.json`` into directory ``path``."""
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    model.save(path / "model.zip")
    if vecnorm is not None:
        vecnorm.save(str(path / "vecnormalize.pkl"))
    (path / "meta.json").write_text(json.dumps(meta, indent=1, default=str))
    return path


@dataclass
class LoadedPolicy:
    """A PPO policy with its normalisation, acting on raw env observations."""

    model: Any
    obs_rms: Any
    clip_obs: float
    epsilon: float
    meta: dict[str, Any]

    @property
    def observation(self) -> str:
        return str(self.meta.get("observation", "edges"))

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.obs_rms is None:
            return obs
        return np.clip(
            (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon), -self.clip_obs, self.clip_obs
        )

    @property
    def residual(self) -> ResidualConfig | None:
        """Set when the network is a residual on the PID follower (``agents.residual``)."""
        r = self.meta.get("residual")
        return ResidualConfig(**r) if r else None

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The network's deterministic output for its own observation (for a residual policy,
        the edges observation followed by the PID's action and memory; ``driver`` handles that)."""
        action, _ = self.model.predict(self.normalize(np.asarray(obs, dtype=np.float32)), deterministic=True)
        return np.asarray(action, dtype=np.float32)

    def driver(self) -> PolicyDriver:
        """A controller on raw env observations: ``reset()`` per episode, ``act(obs)`` per step."""
        return PolicyDriver(self)


class PolicyDriver:
    """Drives ``MineNav-v0`` with a loaded policy, adding the PID follower when it is a residual."""

    def __init__(self, policy: LoadedPolicy) -> None:
        self.policy = policy
        residual = policy.residual
        self.agent: ResidualAgent | None = None
        if residual is not None:
            env_cfg = EnvConfig.from_options(dict(policy.meta.get("ppo", {}).get("env_kwargs", {})))
            gains = policy.meta.get("pid_gains")  # the PID the residual was trained on
            self.agent = ResidualAgent(PIDFollower.for_config(env_cfg, PIDGains(**gains) if gains else None), residual)

    def reset(self) -> None:
        if self.agent is not None:
            self.agent.reset()

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.agent is None:
            return self.policy.act(obs)
        return self.agent.action(self.policy.act(self.agent.observe(obs)))


def load_policy(path: str | Path) -> LoadedPolicy:
    """Load a policy directory (or its ``model.zip``); a missing or corrupt file raises ``PolicyFileError``."""
    import pickle
    import zipfile

    from stable_baselines3 import PPO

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
    obs_rms, clip, eps = None, 10.0, 1e-8
    norm_file = directory / "vecnormalize.pkl"
    if norm_file.is_file():
        try:
            with norm_file.open("rb") as fh:
                vn = pickle.load(fh)
        except (pickle.UnpicklingError, EOFError, AttributeError) as exc:
            raise PolicyFileError(f"{norm_file}: corrupt normalisation statistics ({exc})") from None
        if getattr(vn, "norm_obs", False):
            obs_rms, clip, eps = vn.obs_rms, vn.clip_obs, vn.epsilon
    return LoadedPolicy(model, obs_rms, clip, eps, meta)


def _evaluate(model: Any, eval_env: Any, episodes: int) -> dict[str, float]:
    """Mean return and success rate of the deterministic policy over ``episodes`` episodes."""
    from stable_baselines3.common.evaluation import evaluate_policy

    successes: list[bool] = []

    def record(local: dict[str, Any], _: dict[str, Any]) -> None:
        if local["done"]:
            successes.append(bool(local["info"].get("is_success", False)))

    returns, _ = evaluate_policy(
        model, eval_env, episodes, deterministic=True, return_episode_rewards=True, callback=record
    )
    return {"mean_return": float(np.mean(returns)), "success_rate": float(np.mean(successes))}


def train(
    *,
    observation: str = "edges",
    scenario: Any = "mixed",
    total_timesteps: int = 100_000,
    n_envs: int = 4,
    seed: int = 0,
    out_dir: Path,
    resume: Path | None = None,
    eval_freq: int = 20_000,
    eval_episodes: int = 10,
    checkpoint_freq: int = 50_000,
    config: PPOConfig | None = None,
    progress_bar: bool = True,
    subprocess: bool = True,
    pretrain: DaggerConfig | None = None,
    residual: ResidualConfig | None = None,
) -> Path:
    """Train (or resume) a PPO policy; returns the directory of the final policy.

    ``pretrain``: first fit the actor by DAgger (``agents.imitation``; not when resuming), then
    let only the critic learn for ``pretrain.critic_warmup_steps``.
    ``residual``: learn a correction to the PID follower (``agents.residual``; edges only). With
    ``pretrain`` it is first fitted to the oracle's corrections; without, it starts at exactly
    zero and only the critic learns for the first ``residual.critic_warmup_steps``.

    Writes TensorBoard logs, periodic checkpoints, the best model by the evaluation callback,
    ``final/``, and ``eval_curve.json`` (success rate and return against steps). Ctrl-C saves
    ``interrupted/`` before exiting.
    """
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecNormalize

    cfg = config or PPOConfig()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    eval_seed = seed + 10_000  # every evaluation replays the episodes of this seed
    venv = make_vec_env(scenario, observation, n_envs, seed, subprocess, residual, **cfg.env_kwargs)
    eval_env = make_vec_env(scenario, observation, 1, eval_seed, False, residual, **cfg.env_kwargs)
    if resume is not None:
        loaded_dir = Path(resume).parent if Path(resume).suffix == ".zip" else Path(resume)
        if not (loaded_dir / "model.zip").is_file():
            raise PolicyFileError(f"{resume}: no checkpoint to resume (expected {loaded_dir / 'model.zip'})")
        venv = (
            VecNormalize.load(str(loaded_dir / "vecnormalize.pkl"), venv)
            if (loaded_dir / "vecnormalize.pkl").is_file()
            else VecNormalize(venv)
        )
        model = PPO.load(loaded_dir / "model.zip", env=venv, device="cpu", tensorboard_log=str(out_dir / "tb"))
    else:
        venv = VecNormalize(venv, norm_obs=cfg.normalize_obs, norm_reward=cfg.normalize_reward, gamma=cfg.gamma)
        model = make_model(venv, cfg, seed, tensorboard_log=str(out_dir / "tb"))
    regulariser = None
    if pretrain is not None and resume is None:
        history, data = imitation.pretrain(
            model, venv, scenario, observation, pretrain, seed, progress_bar, residual, **cfg.env_kwargs
        )
        (out_dir / "dagger.json").write_text(json.dumps(history, indent=1))
        regulariser = imitation.ImitationRegulariser(model, venv, data, pretrain, seed)
    warmup = None
    if residual is not None and pretrain is None and resume is None:  # start exactly at the PID
        with torch.no_grad():
            model.policy.action_net.weight.zero_()
            model.policy.action_net.bias.zero_()
            model.policy.log_std.fill_(residual.log_std)
        warmup = CriticWarmup(model.policy, residual.critic_warmup_steps)
    eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    meta = {
        "observation": observation,
        "scenario": scenario,
        "seed": seed,
        "n_envs": n_envs,
        "ppo": asdict(cfg),
        "pretrain": asdict(pretrain) if pretrain is not None and resume is None else None,
        "residual": asdict(residual) if residual is not None else None,
        "pid_gains": asdict(PIDGains()) if residual is not None else None,
    }
    curve: list[dict[str, float]] = []
    if regulariser is not None or warmup is not None:  # the curve's first point: before any PPO update
        eval_env.obs_rms = venv.obs_rms
        eval_env.seed(eval_seed)
        curve.append({"steps": 0, **_evaluate(model, eval_env, eval_episodes)})

    class SyncNormalisation(BaseCallback):
        """Evaluate with the training env's current observation statistics; drive the regulariser."""

        def _on_step(self) -> bool:
            eval_env.obs_rms = venv.obs_rms
            if regulariser is not None:
                regulariser.on_step(self.num_timesteps)
            if warmup is not None:
                warmup.update(self.num_timesteps)
            return True

        def _on_rollout_start(self) -> None:
            if regulariser is not None:
                regulariser.after_update()

    class SaveStatsOnBest(BaseCallback):
        """Keep the normalisation statistics that go with the best model."""

        def _on_step(self) -> bool:
            (out_dir / "best").mkdir(parents=True, exist_ok=True)
            venv.save(str(out_dir / "best" / "vecnormalize.pkl"))
            return True

    class Recorder(BaseCallback):
        def _on_step(self) -> bool:
            ev = self.parent
            curve.append(
                {
                    "steps": int(self.num_timesteps),
                    "mean_return": float(ev.last_mean_reward),
                    "success_rate": float(np.mean(ev._is_success_buffer)) if ev._is_success_buffer else 0.0,
                }
            )
            (out_dir / "eval_curve.json").write_text(json.dumps(curve, indent=1))
            return True

    class SeededEvalCallback(EvalCallback):
        """Every evaluation replays the same episodes (the eval env is re-seeded first), so the
        points of the learning curve and the choice of the best model compare like with like."""

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(eval_seed)
            return super()._on_step()

    evaluator = SeededEvalCallback(
        eval_env,
        n_eval_episodes=eval_episodes,
        eval_freq=max(eval_freq // n_envs, 1),
        best_model_save_path=str(out_dir / "best"),
        deterministic=True,
        callback_after_eval=Recorder(),
        callback_on_new_best=SaveStatsOnBest(),
        verbose=0,
    )
    checkpoints = CheckpointCallback(
        max(checkpoint_freq // n_envs, 1), str(out_dir / "checkpoints"), name_prefix="ppo", save_vecnormalize=True
    )
    callbacks = CallbackList([SyncNormalisation(), evaluator, checkpoints])
    previous = signal.getsignal(signal.SIGINT)
    try:
        model.learn(
            total_timesteps=total_timesteps,
            callback=callbacks,
            progress_bar=progress_bar,
            reset_num_timesteps=resume is None,
            tb_log_name=f"ppo_{observation}_{seed}",
        )
    except KeyboardInterrupt:
        path = save_policy(model, venv, out_dir / "interrupted", meta | {"steps": int(model.num_timesteps)})
        print(f"\ninterrupted: checkpoint saved to {path} at {model.num_timesteps} steps")
        raise
    finally:
        signal.signal(signal.SIGINT, previous)
        venv.close()
        eval_env.close()
    final = save_policy(model, venv, out_dir / "final", meta | {"steps": int(model.num_timesteps)})
    best = out_dir / "best" / "best_model.zip"
    if best.is_file():  # give the best model the same layout as the final one
        (out_dir / "best" / "model.zip").write_bytes(best.read_bytes())
        (out_dir / "best" / "meta.json").write_text(json.dumps(meta, indent=1, default=str))
    return final
