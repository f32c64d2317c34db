"""PPO policies (stable-baselines3) for ``MineNav``: hyperparameters, training, resuming.

``train`` writes saved policies (``agents.policy``: ``final/``, ``best/``, checkpoints) and the
run's curve; ``resume_point`` finds where an interrupted run goes on from.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback, EvalCallback
from stable_baselines3.common.vec_env import VecNormalize, sync_envs_normalization

from mine_nav_common.atomic import write_text
from mine_nav_common.options import enum_value, in_range, merge_options, positive
from mine_nav_env import ENV_ID, STATE_LAYOUT  # importing mine_nav_env registers the env

from . import imitation
from .encoders import ScanCNN
from .envs import TrainingWrappers, VecEnvKind, make_training_vec_env
from .imitation import CriticWarmup, DaggerConfig, ImitationRegulariser
from .pid import EDGES_ONLY
from .policy import PolicyFileError, save_policy
from .residual import ResidualConfig
from .symmetry import MirrorStraight, MirrorTurn


class Encoder(StrEnum):
    """How the policy reads its observation before the MLP."""

    MLP = "mlp"
    """Directly: the MLP takes the observation (SB3's ``FlattenExtractor``)."""
    CNN = "cnn"
    """A 1-D CNN over the scan first (``agents.encoders.ScanCNN``; ``scan`` observations only)."""


class LRSchedule(StrEnum):
    """How the learning rate moves over a run."""

    CONSTANT = "constant"
    """``learning_rate`` throughout."""
    LINEAR = "linear"
    """From ``learning_rate`` down to 0 at the run's last step (rl-zoo3's ``lin_`` prefix)."""


@dataclass(frozen=True)
class PPOConfig:
    """All PPO hyperparameters in one place (stable-baselines3's names and meanings)."""

    learning_rate: float = 1e-4
    """Adam step size. Small: PPO fine-tunes an actor already fitted to the PID (``agents.imitation``)."""
    lr_schedule: LRSchedule = LRSchedule.CONSTANT
    """'constant', or 'linear': ``learning_rate`` falls to 0 by the run's end."""
    n_steps: int = 512
    """Env steps per env between updates (the rollout is n_steps x n_envs)."""
    batch_size: int = 256
    """Minibatch size of each gradient step, env steps."""
    n_epochs: int = 5
    """Passes over each rollout."""
    gamma: float = 0.995
    """Discount per env step (0.1 s): a horizon of about 20 s, since a turn taken too fast ends in a
    collision seconds later."""
    gae_lambda: float = 0.95
    """GAE's bias-variance trade-off."""
    clip_range: float = 0.2
    """PPO's clipping of the probability ratio."""
    ent_coef: float = 0.0
    """Entropy bonus weight."""
    vf_coef: float = 0.5
    """Value loss weight."""
    max_grad_norm: float = 0.5
    """Gradient norm clip."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer sizes of the actor and of the critic (MLP)."""
    log_std_init: float = -0.5
    """Initial log standard deviation of the Gaussian action noise (action units; with ``use_sde``,
    of the noise's weights on the policy's last hidden layer)."""
    use_sde: bool = False
    """Generalised state-dependent exploration (Raffin et al. 2021): the action noise is a function
    of the state, drawn anew every ``sde_sample_freq`` steps, so that it persists for as long."""
    sde_sample_freq: int = -1
    """With ``use_sde``: draw the noise's weights every this many steps (-1: once per rollout)."""
    encoder: Encoder = Encoder.MLP
    """'mlp', or 'cnn' (a 1-D CNN over the scan, then the MLP; ``scan`` observations only)."""
    normalize_obs: bool = True
    """Normalise observations by running statistics (``VecNormalize``)."""
    normalize_reward: bool = True
    """Scale rewards by the running return's standard deviation (``VecNormalize``)."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Env options for training and evaluation (``MineNav`` keywords, e.g. ``{"reward": {"collision": 50}}``)."""
    training_only_env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Env options for the training envs only, over ``env_kwargs`` (merged option by option), e.g.
    ``{"roadway": {"side_branch_straight": 0.8}}``: more of one manoeuvre than evaluation shows."""
    mirror_turn: MirrorTurn = MirrorTurn.NONE
    """'left' or 'right': the policy sees every such turn as the mirror image of the other
    (``agents.symmetry``), in training and when it drives, and so learns one turn for both;
    ``edges`` observations with the branch or ``scan`` with ``scan_state``, not with a residual."""
    start_along_route: float = 0.0
    """Training envs only (``task.start_along_route``): the probability that an episode starts at
    rest at a point drawn along the route rather than at its start, 0-1. Evaluation starts at the start."""
    mirror_start_up: float = 0.0
    """Training envs only, with ``mirror_turn``: the probability that an episode starts with the
    mirror up, 0-1. The latch only moves on a turn command, so with 0 a straight-on pass before the
    first turn is only ever seen unmirrored. Evaluation and driving start it down."""
    mirror_straight: MirrorStraight = MirrorStraight.LATCH
    """With ``mirror_turn``, what the mirror does while the command is straight on: 'latch' (stays
    as the last turn left it) or 'open_side' (shows the scan's roomier half on the unmirrored
    turn's side; ``scan`` only), in training and when the policy drives."""
    mirror_margin: float = 0.0
    """With mirror_straight 'open_side': the open side changes hand only when the other half of the
    scan is roomier by more than this share of the halves' summed ranges, 0-1 (``MirrorLatch``);
    0: at every crossing of a straight drift's centre line."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "encoder", enum_value(Encoder, self.encoder, "PPOConfig.encoder"))
        object.__setattr__(self, "mirror_turn", enum_value(MirrorTurn, self.mirror_turn, "PPOConfig.mirror_turn"))
        object.__setattr__(self, "lr_schedule", enum_value(LRSchedule, self.lr_schedule, "PPOConfig.lr_schedule"))
        object.__setattr__(
            self, "mirror_straight", enum_value(MirrorStraight, self.mirror_straight, "PPOConfig.mirror_straight")
        )
        positive(self, "learning_rate", "n_steps", "batch_size", "n_epochs", "clip_range", "max_grad_norm")
        positive(self, "ent_coef", "vf_coef", allow_zero=True)
        if not isinstance(self.sde_sample_freq, int) or not (self.sde_sample_freq == -1 or self.sde_sample_freq >= 1):
            raise ValueError(f"PPOConfig.sde_sample_freq must be -1 or an integer >= 1, got {self.sde_sample_freq!r}")
        in_range(self, "gamma", 0.0, 1.0)
        in_range(self, "start_along_route", 0.0, 1.0)
        in_range(self, "mirror_start_up", 0.0, 1.0)
        if self.mirror_start_up and self.mirror_turn is MirrorTurn.NONE:
            raise ValueError("PPOConfig.mirror_start_up needs a mirror_turn ('left' or 'right')")
        if self.mirror_straight is not MirrorStraight.LATCH:
            if self.mirror_turn is MirrorTurn.NONE:
                raise ValueError("PPOConfig.mirror_straight needs a mirror_turn ('left' or 'right')")
            if self.mirror_start_up:
                raise ValueError(
                    "PPOConfig.mirror_start_up is for mirror_straight='latch': 'open_side' sets the mirror itself"
                )
        in_range(self, "mirror_margin", 0.0, 1.0)
        if self.mirror_margin and self.mirror_straight is not MirrorStraight.OPEN_SIDE:
            raise ValueError("PPOConfig.mirror_margin is for mirror_straight='open_side'")
        in_range(self, "gae_lambda", 0.0, 1.0)
        if not self.net_arch or not all(isinstance(n, int) and n > 0 for n in self.net_arch):
            raise ValueError(f"PPOConfig.net_arch must be positive integers, got {self.net_arch!r}")

    def training_env_kwargs(self) -> dict[str, Any]:
        """``env_kwargs`` with ``training_only_env_kwargs`` over them and ``start_along_route`` set
        in the task (when it is not 0)."""
        extra = dict(self.training_only_env_kwargs)
        if self.start_along_route:
            extra = merge_options(extra, {"task": {"start_along_route": self.start_along_route}})
        return merge_options(self.env_kwargs, extra)

    @property
    def scan_state(self) -> bool:
        """Does a ``scan`` observation end with the loader's state (the env's ``scan_state``)?"""
        return bool(self.env_kwargs.get("scan_state", False))

    def policy_kwargs(self) -> dict[str, Any]:
        kwargs: dict[str, Any] = {"net_arch": list(self.net_arch), "log_std_init": self.log_std_init}
        if self.encoder is Encoder.CNN:
            kwargs["features_extractor_class"] = ScanCNN
            kwargs["features_extractor_kwargs"] = {"state_size": STATE_LAYOUT.size if self.scan_state else 0}
        return kwargs


def _linear(start: float) -> Callable[[float], float]:
    """SB3's schedule convention: a function of the progress remaining, 1 at the start, 0 at the end."""
    # written out because SB3's get_linear_fn warns that it is deprecated in the releases we install
    return lambda progress_remaining: start * progress_remaining


def make_model(venv: Any, config: PPOConfig, seed: int, tensorboard_log: str | None = None) -> Any:
    """An SB3 PPO with the MLP policy and these hyperparameters, on the CPU."""
    c = config
    return PPO(
        "MlpPolicy",
        venv,
        learning_rate=c.learning_rate if c.lr_schedule is LRSchedule.CONSTANT else _linear(c.learning_rate),
        n_steps=c.n_steps,
        batch_size=c.batch_size,
        n_epochs=c.n_epochs,
        gamma=c.gamma,
        gae_lambda=c.gae_lambda,
        clip_range=c.clip_range,
        ent_coef=c.ent_coef,
        vf_coef=c.vf_coef,
        max_grad_norm=c.max_grad_norm,
        use_sde=c.use_sde,
        sde_sample_freq=c.sde_sample_freq,
        policy_kwargs=c.policy_kwargs(),
        seed=seed,
        device="cpu",
        verbose=0,
        tensorboard_log=tensorboard_log,
    )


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


class SeededEvalCallback(EvalCallback):
    """``EvalCallback`` whose every evaluation replays the same episodes (the eval env is re-seeded
    with ``eval_seed`` first), so the points of the learning curve and the choice of the best model
    compare like with like. It also writes ``curve_path``: success rate and return against steps,
    after ``initial`` (a point measured before the first update, or none)."""

    def __init__(
        self,
        *args: Any,
        eval_seed: int,
        curve_path: Path,
        initial: list[dict[str, float]],
        on_evaluation: Callable[[list[dict[str, float]]], None] | None = None,
        **kwargs: Any,
    ):
        super().__init__(*args, **kwargs)
        self.eval_seed, self.curve_path, self.curve = eval_seed, curve_path, list(initial)
        self.on_evaluation = on_evaluation

    def _on_step(self) -> bool:
        evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if evaluating:
            self.eval_env.seed(self.eval_seed)
        keep_going = super()._on_step()
        if evaluating:
            successes = self.evaluations_successes[-1] if self.evaluations_successes else []
            self.curve.append(
                {
                    "steps": int(self.num_timesteps),
                    "mean_return": float(np.mean(self.evaluations_results[-1])),
                    "success_rate": float(np.mean(successes)) if successes else 0.0,
                }
            )
            write_text(self.curve_path, json.dumps(self.curve, indent=1))
            if self.on_evaluation is not None:
                self.on_evaluation(self.curve)
        return keep_going


class SaveStatsOnBest(BaseCallback):
    """Keep the normalisation statistics that go with the best model (``EvalCallback``'s new-best hook)."""

    def __init__(self, directory: Path) -> None:
        super().__init__()
        self.directory = directory

    def _on_step(self) -> bool:
        self.directory.mkdir(parents=True, exist_ok=True)
        self.model.get_vec_normalize_env().save(str(self.directory / "vecnormalize.pkl"))
        return True


class ActorSchedule(BaseCallback):
    """Drives the actor's schedule during PPO: the critic warm-up (``imitation.CriticWarmup``) and,
    after DAgger, the imitation minibatches between updates (``imitation.ImitationRegulariser``)."""

    def __init__(self, warmup: CriticWarmup | None, regulariser: ImitationRegulariser | None) -> None:
        super().__init__()
        self.warmup, self.regulariser = warmup, regulariser

    def _on_step(self) -> bool:
        if self.regulariser is not None:
            self.regulariser.on_step(self.num_timesteps)
        if self.warmup is not None:
            self.warmup.update(self.num_timesteps)
        return True

    def _on_rollout_start(self) -> None:
        if self.regulariser is not None:
            self.regulariser.after_update()


def _policy_dir(path: Path) -> Path:
    """The policy directory of a ``model.zip`` or of a directory."""
    return Path(path).parent if Path(path).suffix == ".zip" else Path(path)


@dataclass(frozen=True)
class ResumePoint:
    """Where an interrupted run goes on from: a saved model, its normalisation and its curve."""

    model: Path
    """The SB3 model file."""
    stats: Path | None
    """Its ``VecNormalize`` statistics (None: none were saved)."""
    steps: int
    """The env steps it was trained for."""
    curve: list[dict[str, float]]
    """The run's evaluation curve up to those steps (later points were measured on a policy lost)."""


_CHECKPOINT = re.compile(r"ppo_(\d+)_steps\.zip")


def resume_point(resume: str | Path) -> ResumePoint:
    """The newest saved state of a run, from the run's directory (its ``checkpoints/`` and
    ``final/``, whichever is newer), a checkpoint ``RUN/checkpoints/ppo_N_steps.zip`` (with its
    ``ppo_vecnormalize_N_steps.pkl``), or a policy directory (``model.zip``, ``vecnormalize.pkl``
    and ``meta.json``, as ``final/`` or ``interrupted/``); raises ``PolicyFileError`` naming what
    it looked for."""
    path = Path(resume)
    if path.is_dir() and not (path / "model.zip").is_file():  # a run directory
        points = [
            resume_point(p) for p in (path / "checkpoints").glob("ppo_*_steps.zip") if _CHECKPOINT.fullmatch(p.name)
        ]
        points += [resume_point(path / d) for d in ("final", "interrupted") if (path / d / "model.zip").is_file()]
        if not points:
            raise PolicyFileError(
                f"{path}: no checkpoint to resume (looked for {path / 'checkpoints' / 'ppo_N_steps.zip'}, "
                f"{path / 'final' / 'model.zip'} and {path / 'interrupted' / 'model.zip'})"
            )
        return max(points, key=lambda p: p.steps)
    if (match := _CHECKPOINT.fullmatch(path.name)) is not None:  # CheckpointCallback's files
        if not path.is_file():
            raise PolicyFileError(f"{path}: no such checkpoint")
        steps = int(match.group(1))
        stats = path.with_name(f"ppo_vecnormalize_{steps}_steps.pkl")
        return ResumePoint(path, stats if stats.is_file() else None, steps, _curve_to(path.parent.parent, steps))
    directory = _policy_dir(path)
    if not (directory / "model.zip").is_file():
        raise PolicyFileError(f"{resume}: no checkpoint to resume (expected {directory / 'model.zip'})")
    meta = directory / "meta.json"
    steps = int(json.loads(meta.read_text()).get("steps", 0)) if meta.is_file() else 0
    curve_dir = directory if (directory / "eval_curve.json").is_file() else directory.parent
    stats = directory / "vecnormalize.pkl"
    return ResumePoint(directory / "model.zip", stats if stats.is_file() else None, steps, _curve_to(curve_dir, steps))


def _curve_to(run: Path, steps: int) -> list[dict[str, float]]:
    """The points of ``run/eval_curve.json`` measured at ``steps`` or before (none without the file)."""
    curve_file = run / "eval_curve.json"
    curve = json.loads(curve_file.read_text()) if curve_file.is_file() else []
    return [p for p in curve if p["steps"] <= steps]


def _resume_model(point: ResumePoint, venv: Any, tensorboard_log: str) -> tuple[Any, Any]:
    """(PPO, VecNormalize) continued from a resume point."""
    venv = VecNormalize.load(str(point.stats), venv) if point.stats is not None else VecNormalize(venv)
    return PPO.load(point.model, env=venv, device="cpu", tensorboard_log=tensorboard_log), venv


def _start_at_zero(model: Any, residual: ResidualConfig) -> CriticWarmup:
    """A residual without DAgger starts at exactly the PID: a zero action head, the critic alone first."""
    with torch.no_grad():
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()
        model.policy.log_std.fill_(residual.log_std)
    return CriticWarmup(model.policy, residual.critic_warmup_steps)


def vec_env_kind(vec_env: VecEnvKind | str | None, wrapped: bool, n_envs: int) -> VecEnvKind:
    """``train``'s ``vec_env`` as a ``VecEnvKind`` (None: the default for wrapped or bare envs)."""
    if vec_env is None:
        if not wrapped:
            return VecEnvKind.NATIVE
        return VecEnvKind.SUBPROCESS if n_envs > 1 else VecEnvKind.IN_PROCESS
    try:
        return VecEnvKind(vec_env)
    except ValueError:
        raise ValueError(f"vec_env: {vec_env!r} is not valid; valid options: {[k.value for k in VecEnvKind]}") from None


def policy_settings(
    observation: str,
    scenario: str | list[str],
    seed: int,
    n_envs: int,
    config: PPOConfig,
    pretrain: DaggerConfig | None,
    residual: ResidualConfig | None,
) -> dict[str, Any]:
    """The settings that make a run's policy, as its ``meta.json`` records them (with the env ID,
    the stepping of the envs and the PID gains beside them)."""
    return {
        "env_id": ENV_ID,
        "observation": observation,
        "scenario": scenario,
        "seed": seed,
        "n_envs": n_envs,
        "ppo": asdict(config),
        "pretrain": asdict(pretrain) if pretrain is not None else None,
        "residual": asdict(residual) if residual is not None else None,
    }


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
    vec_env: VecEnvKind | str | None = None,
    workers: int = 1,
    pretrain: DaggerConfig | None = None,
    residual: ResidualConfig | None = None,
    on_evaluation: Callable[[list[dict[str, float]], Callable[[Path], Path]], None] | None = None,
) -> Path:
    """Train (or resume) a PPO policy for ``total_timesteps`` env steps in all; returns the
    directory of the final policy.

    ``resume``: go on from the newest saved state of a run (``resume_point``: its directory, a
    checkpoint or a policy directory), its model, normalisation statistics and evaluation curve, to
    ``total_timesteps``; the evaluations and checkpoints fall at the same steps as in a run never
    stopped. A run already trained that far returns its ``final/``.

    ``on_evaluation(curve, save)``, if given, runs after every evaluation with the learning curve
    so far and ``save(directory)``, which writes the current policy there (as ``final/``, with the
    curve) for resuming with ``resume=directory``: how a Ray Tune trial reports and checkpoints.
    Resuming from a directory with an ``eval_curve.json`` continues that curve.

    ``vec_env``: how the ``n_envs`` training envs (and DAgger's) are stepped (``VecEnvKind``;
    ``workers``: the native vector env's processes). Default: native for plain PPO; with
    ``pretrain`` or ``residual``, subprocesses, the set-up the shipped models were trained in.
    ``pretrain``: first fit the actor by DAgger (``agents.imitation``; not when resuming), then
    let only the critic learn for ``pretrain.critic_warmup_steps``.
    ``residual``: learn a correction to the PID follower (``agents.residual``; edges only). With
    ``pretrain`` it is first fitted to the oracle's corrections; without, it starts at exactly
    zero and only the critic learns for the first ``residual.critic_warmup_steps``.

    Writes TensorBoard logs, periodic checkpoints, the best model by the evaluation callback,
    ``final/``, and ``eval_curve.json`` (success rate and return against steps). Ctrl-C saves
    ``interrupted/`` before exiting.
    """
    cfg = config or PPOConfig()
    if pretrain is not None and cfg.mirror_turn is not MirrorTurn.NONE:
        raise ValueError(
            "PPOConfig.mirror_turn is for PPO from scratch: DAgger's teacher labels the roadway unmirrored"
        )
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    point = resume_point(resume) if resume is not None else None
    done = point.steps if point is not None else 0
    if point is not None and done >= total_timesteps and (out_dir / "final" / "model.zip").is_file():
        return out_dir / "final"  # trained to the end before: nothing left to do
    torch.set_num_threads(1)
    eval_seed = seed + 10_000  # every evaluation replays the episodes of this seed
    tensorboard_log = str(out_dir / "tb")
    kind = vec_env_kind(vec_env, pretrain is not None or residual is not None, n_envs)
    train_kwargs = cfg.training_env_kwargs()
    wrappers = TrainingWrappers(
        residual=residual,
        mirror_turn=cfg.mirror_turn,
        mirror_straight=cfg.mirror_straight,
        mirror_margin=cfg.mirror_margin,
    )
    training_wrappers = replace(wrappers, mirror_start_up=cfg.mirror_start_up)
    # a resumed run's envs go on with other roadways than the run's first ones (seeded past them)
    venv = make_training_vec_env(
        kind, scenario, observation, n_envs, seed + done, workers, training_wrappers, **train_kwargs
    )
    # one env, wrapped as the training envs are (but starting as a driver does), for VecNormalize's statistics to sync
    eval_kind = VecEnvKind.NATIVE if kind is VecEnvKind.NATIVE else VecEnvKind.IN_PROCESS
    eval_env = make_training_vec_env(eval_kind, scenario, observation, 1, eval_seed, 1, wrappers, **cfg.env_kwargs)
    if point is not None:
        model, venv = _resume_model(point, venv, tensorboard_log)
    else:
        venv = VecNormalize(venv, norm_obs=cfg.normalize_obs, norm_reward=cfg.normalize_reward, gamma=cfg.gamma)
        model = make_model(venv, cfg, seed, tensorboard_log=tensorboard_log)
    regulariser = warmup = None
    if pretrain is not None and resume is None:
        history, data = imitation.pretrain(
            model, venv, scenario, observation, pretrain, seed, progress_bar, residual, kind, **train_kwargs
        )
        (out_dir / "dagger.json").write_text(json.dumps(history, indent=1))
        regulariser = ImitationRegulariser(model, venv, data, pretrain, seed)
    if residual is not None and pretrain is None and resume is None:
        warmup = _start_at_zero(model, residual)
    eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    meta = {
        **policy_settings(observation, scenario, seed, n_envs, cfg, pretrain if resume is None else None, residual),
        "trained_from": "residual" if residual is not None else "dagger" if pretrain is not None else "scratch",
        "vec_env": kind.value,
        "workers": workers if kind is VecEnvKind.NATIVE else None,
        "pid_gains": asdict(EDGES_ONLY) if residual is not None else None,
    }
    initial: list[dict[str, float]] = list(point.curve) if point is not None else []
    if regulariser is not None or warmup is not None:  # the curve's first point: before any PPO update
        sync_envs_normalization(venv, eval_env)
        eval_env.seed(eval_seed)
        initial.append({"steps": 0, **_evaluate(model, eval_env, eval_episodes)})
    evaluator = SeededEvalCallback(
        eval_env,
        n_eval_episodes=eval_episodes,
        eval_freq=max(eval_freq // n_envs, 1),
        log_path=str(out_dir),
        best_model_save_path=str(out_dir / "best"),
        deterministic=True,
        callback_on_new_best=SaveStatsOnBest(out_dir / "best"),
        verbose=0,
        eval_seed=eval_seed,
        curve_path=out_dir / "eval_curve.json",
        initial=initial,
        on_evaluation=None if on_evaluation is None else lambda curve: on_evaluation(curve, save),
    )

    def save(directory: Path) -> Path:
        path = save_policy(model, venv, directory, meta | {"steps": int(model.num_timesteps)})
        write_text(path / "eval_curve.json", json.dumps(evaluator.curve, indent=1))
        return path

    checkpoints = CheckpointCallback(
        max(checkpoint_freq // n_envs, 1), str(out_dir / "checkpoints"), name_prefix="ppo", save_vecnormalize=True
    )
    if point is not None:  # the evaluations and checkpoints fall at the same steps as if never stopped
        evaluator.n_calls = checkpoints.n_calls = done // n_envs
        evaluator.best_mean_reward = max((p["mean_return"] for p in point.curve), default=-np.inf)
    try:
        model.learn(
            total_timesteps=max(total_timesteps - done, 0),
            callback=CallbackList([ActorSchedule(warmup, regulariser), evaluator, checkpoints]),
            progress_bar=progress_bar,
            reset_num_timesteps=point is None,
            tb_log_name=f"ppo_{observation}_{seed}",
        )
    except KeyboardInterrupt:
        path = save_policy(model, venv, out_dir / "interrupted", meta | {"steps": int(model.num_timesteps)})
        print(f"\ninterrupted: checkpoint saved to {path} at {model.num_timesteps} steps")
        raise
    finally:
        venv.close()
        eval_env.close()
    final = save_policy(model, venv, out_dir / "final", meta | {"steps": int(model.num_timesteps)})
    best = out_dir / "best" / "best_model.zip"
    if best.is_file():  # give the best model the same layout as the final one
        (out_dir / "best" / "model.zip").write_bytes(best.read_bytes())
        write_text(out_dir / "best" / "meta.json", json.dumps(meta, indent=1, default=str))
    return final
