"""DAgger: a warm start for a PPO policy (Ross, Gordon & Bagnell, 2011).

For a policy that drives alone the expert is the PID follower. It runs in shadow on every step
and sees the same observations as the learner (the ``edges`` part), so its internal state
(integral, last known half-width, junction plan) follows the trajectory actually driven, and
it labels every visited state with its action. For a residual policy (``agents.residual``) the
expert is the ground-truth oracle: the labels are its corrections to the PID (a privileged
teacher, used in training only). The action executed is the expert's with probability ``beta``
and the learner's otherwise; ``beta`` shrinks by a factor ``beta_decay`` every round, so later
data come from the states the learner itself reaches. The actor of the SB3 policy is fitted to
all labels so far by least squares on its mean action.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from mine_nav_common.options import positive
from mine_nav_env import EnvConfig

from .envs import TrainingWrappers, VecEnvKind, make_training_vec_env
from .pid import EDGES_ONLY, PIDFollower
from .residual import RESIDUAL_LAYOUT as R
from .residual import ResidualConfig

_STRAIGHT = R.command.start + 1  # the command one-hot is [left, straight, right]


@dataclass(frozen=True)
class DaggerConfig:
    """DAgger iterations and the behaviour-cloning fit."""

    iterations: int = 8
    """Data-collection rounds (the first drives the PID alone)."""
    steps_per_iteration: int = 40_000
    """Environment steps collected per round (over 4 envs)."""
    beta_decay: float = 0.7
    """The PID drives with probability beta_decay ** round."""
    epochs: int = 10
    """Passes over all data collected so far, per round."""
    batch_size: int = 256
    """Minibatch size of the fit, labelled steps."""
    learning_rate: float = 1e-3
    """Adam step size of the fit."""
    log_std: float = -1.2
    """Log standard deviation of the policy's action noise after pretraining (PPO explores from here)."""
    critic_warmup_steps: int = 40_000
    """PPO steps at the start of fine-tuning during which only the critic learns."""
    bc_steps_per_update: int = 8
    """During PPO, minibatches of the imitation loss on the DAgger data after every PPO update
    (keeps the actor near the PID where the PPO gradient has nothing better to say; 0: none)."""
    oracle_look_ahead: float = 3.0
    """Pure-pursuit look-ahead of the oracle whose corrections label a residual policy, m. Shorter
    than the reference oracle's 5 m, so it holds the route more tightly (README, residual policy)."""

    def __post_init__(self) -> None:
        positive(
            self, "iterations", "steps_per_iteration", "epochs", "batch_size", "learning_rate", "oracle_look_ahead"
        )
        positive(self, "critic_warmup_steps", "bc_steps_per_update", allow_zero=True)
        if not 0.0 <= self.beta_decay <= 1.0:
            raise ValueError(f"DaggerConfig.beta_decay must be in [0, 1], got {self.beta_decay}")


class _PIDTeacher:
    """Labels: the PID follower's action, from shadow PIDs on the ``edges`` part of "both"."""

    def __init__(self, n_envs: int, observation: str, env_kwargs: dict[str, Any]) -> None:
        cfg = EnvConfig.from_options(env_kwargs)
        self.pids = [PIDFollower.for_config(cfg, EDGES_ONLY) for _ in range(n_envs)]
        self.observation = observation

    def start(self, obs: Any, venv: Any) -> None:
        for pid in self.pids:
            pid.reset()

    def label(self, obs: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(learner observations, labels, the expert's action in the env's action space)."""
        expert = np.stack([pid.act(o) for pid, o in zip(self.pids, obs["edges"], strict=True)]).astype(np.float32)
        return obs[self.observation], expert, expert

    def after_step(self, dones: np.ndarray, infos: Any, venv: Any) -> None:
        for i in np.flatnonzero(dones):
            self.pids[i].reset()


class _OracleResidualTeacher:
    """Labels for a residual policy (``PIDResidual`` over ``OracleLabels``): the oracle's steering
    correction to the PID, ``(oracle - pid) / scale``, where the PID is following the roadway (no
    junction plan, command straight), and zero elsewhere; the speed correction is zero.

    Through junctions the oracle, which knows the route, takes another line than the PID's plan;
    corrections towards it that the PID's plan does not expect end in the wall, so there the
    residual learns to leave the PID alone.
    """

    def __init__(self, scale: float) -> None:
        self.scale = scale

    def start(self, obs: np.ndarray, venv: Any) -> None:
        self.oracle = np.stack([i["oracle_action"] for i in venv.unwrapped.reset_infos]).astype(np.float32)

    def label(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pid = obs[:, R.pid_action]
        exact = (self.oracle - pid) / self.scale  # drives exactly the oracle's action
        label = np.zeros_like(exact)
        following = (obs[:, R.plan] < 0.5) & (obs[:, _STRAIGHT] > 0.5)
        label[following, 0] = np.clip(exact[following, 0], -1.0, 1.0)
        return obs, label, exact

    def after_step(self, dones: np.ndarray, infos: Any, venv: Any) -> None:
        fresh = [
            venv.unwrapped.reset_infos[i] if done else info
            for i, (done, info) in enumerate(zip(dones, infos, strict=True))
        ]
        self.oracle = np.stack([i["oracle_action"] for i in fresh]).astype(np.float32)


def collect(
    venv: Any,
    teacher: Any,
    steps: int,
    beta: float,
    learner: Any | None,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """Drive ``steps`` transitions, labelling every visited state by ``teacher``.

    Returns the learner observations, the labels and driving stats. ``learner`` maps a batch of
    learner observations to actions; each env's action is the expert's with probability ``beta``.
    """
    xs, ys = [], []
    episodes = successes = 0
    obs = venv.reset()
    teacher.start(obs, venv)
    for _ in range(-(-steps // venv.num_envs)):
        x, y, expert = teacher.label(obs)
        xs.append(x)
        ys.append(y)
        action = expert
        if learner is not None:
            mine = rng.random(venv.num_envs) >= beta
            action = np.where(mine[:, None], learner(x), expert)
        obs, _, dones, infos = venv.step(action)
        for i in np.flatnonzero(dones):  # SB3 vector envs reset a finished env at once
            episodes += 1
            successes += bool(infos[i]["success"])
        teacher.after_step(dones, infos, venv)
    stats = {"episodes": episodes, "success_rate": successes / max(episodes, 1)}
    return np.concatenate(xs), np.concatenate(ys), stats


def _actor_mean(policy: Any, x: torch.Tensor) -> torch.Tensor:
    """The SB3 actor's mean action for a batch of normalised observations."""
    return policy.action_net(policy.mlp_extractor.forward_actor(policy.extract_features(x)))


def _actor_params(policy: Any) -> list[torch.nn.Parameter]:
    return [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters()]


def _bc_step(policy: Any, opt: torch.optim.Optimizer, x: torch.Tensor, y: torch.Tensor) -> float:
    """One least-squares step of the actor's mean action towards the labels."""
    loss = torch.nn.functional.mse_loss(_actor_mean(policy, x), y)
    opt.zero_grad()
    loss.backward()
    opt.step()
    return loss.item()


def _fit(policy: Any, x: np.ndarray, y: np.ndarray, config: DaggerConfig, rng: np.random.Generator) -> float:
    """Fit the actor's mean action to the labels; returns the last epoch's mean loss."""
    opt = torch.optim.Adam(_actor_params(policy), lr=config.learning_rate)
    xt, yt = torch.as_tensor(x), torch.as_tensor(y)
    loss_sum = 0.0
    for _ in range(config.epochs):
        order = torch.as_tensor(rng.permutation(len(x)))
        losses = [
            _bc_step(policy, opt, xt[idx], yt[idx])
            for idx in (order[i : i + config.batch_size] for i in range(0, len(x), config.batch_size))
        ]
        loss_sum = float(np.mean(losses))
    return loss_sum


def pretrain(
    model: Any,
    vecnorm: Any,
    scenario: Any,
    observation: str,
    config: DaggerConfig,
    seed: int,
    progress: bool = True,
    residual: ResidualConfig | None = None,
    vec_env: VecEnvKind = VecEnvKind.SUBPROCESS,
    **env_kwargs: Any,
) -> tuple[list[dict[str, float]], tuple[np.ndarray, np.ndarray]]:
    """DAgger into ``model``'s actor; sets ``vecnorm``'s observation statistics from the data.

    The expert is the PID follower, or for a ``residual`` policy the oracle's corrections to
    the PID (``_OracleResidualTeacher``). Returns one record per round (steps so far, beta,
    episodes and success rate of the round's driving, the fit's loss) and the data: raw learner
    observations and their labels. ``vec_env``: how its 4 envs are stepped.
    """
    from tqdm.auto import tqdm

    rng = np.random.default_rng(seed)
    n_envs = 4
    look_ahead = None if residual is None else config.oracle_look_ahead
    venv_args = (scenario, "both" if residual is None else "edges", n_envs, seed + 20_000)
    venv = make_training_vec_env(vec_env, *venv_args, 1, TrainingWrappers(look_ahead, residual), **env_kwargs)
    if residual is None:
        teacher: Any = _PIDTeacher(n_envs, observation, env_kwargs)
    else:
        teacher = _OracleResidualTeacher(residual.scale)
    policy = model.policy
    xs: list[np.ndarray] = []  # raw, for the regulariser (whose statistics move on during PPO)
    normalised: list[np.ndarray] = []  # the same, normalised once: the statistics stay fixed here
    ys: list[np.ndarray] = []
    history = []

    def learner(o: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            x = torch.as_tensor(vecnorm.normalize_obs(o).astype(np.float32))
            return np.clip(_actor_mean(policy, x).numpy(), -1.0, 1.0)

    expert = "the PID" if residual is None else "the oracle's corrections"
    bar = tqdm(range(config.iterations), desc=f"DAgger from {expert}", disable=not progress)
    for k in bar:
        beta = config.beta_decay**k
        x, y, stats = collect(venv, teacher, config.steps_per_iteration, beta, learner if k else None, rng)
        xs.append(x)
        ys.append(y)
        if k == 0:  # the normalisation PPO will go on updating starts from the expert's states
            vecnorm.obs_rms.mean = x.mean(0).astype(np.float64)
            vecnorm.obs_rms.var = x.var(0).astype(np.float64)
            vecnorm.obs_rms.count = float(len(x))
        normalised.append(vecnorm.normalize_obs(x).astype(np.float32))
        loss = _fit(policy, np.concatenate(normalised), np.concatenate(ys), config, rng)
        history.append({"steps": sum(len(a) for a in xs), "beta": beta, **stats, "loss": loss})
        bar.set_postfix(loss=f"{loss:.4f}", drove=f"{stats['success_rate']:.0%}")
    venv.close()
    with torch.no_grad():
        policy.log_std.fill_(config.log_std if residual is None else residual.log_std)
    return history, (np.concatenate(xs), np.concatenate(ys))


class ImitationRegulariser:
    """During PPO: critic warm-up first, then a few imitation minibatches after every PPO update."""

    def __init__(
        self, model: Any, vecnorm: Any, data: tuple[np.ndarray, np.ndarray], config: DaggerConfig, seed: int = 0
    ) -> None:
        self.policy, self.vecnorm, self.config = model.policy, vecnorm, config
        self.x, self.y = data
        self.warmup = CriticWarmup(self.policy, config.critic_warmup_steps)
        self.opt = torch.optim.Adam(_actor_params(self.policy), lr=model.lr_schedule(1.0))
        self.rng = np.random.default_rng(seed)

    def on_step(self, num_timesteps: int) -> None:
        self.warmup.update(num_timesteps)

    def after_update(self) -> None:
        """Call between PPO updates (SB3's rollout start)."""
        if self.warmup.frozen:
            return
        for _ in range(self.config.bc_steps_per_update):
            idx = self.rng.integers(len(self.x), size=self.config.batch_size)
            x = torch.as_tensor(self.vecnorm.normalize_obs(self.x[idx]).astype(np.float32))
            _bc_step(self.policy, self.opt, x, torch.as_tensor(self.y[idx]))


class CriticWarmup:
    """Freeze the actor (and its noise) for the first steps of PPO, so the critic catches up first."""

    def __init__(self, policy: Any, steps: int) -> None:
        self.params = [*_actor_params(policy), policy.log_std]
        self.steps = steps
        self.frozen = steps > 0
        for p in self.params:
            p.requires_grad_(not self.frozen)

    def update(self, num_timesteps: int) -> None:
        if self.frozen and num_timesteps >= self.steps:
            self.frozen = False
            for p in self.params:
                p.requires_grad_(True)
