"""Scripted evaluation of controllers on scenario families or files.

    python -m agents.evaluate --controller pid --controller oracle --controller ppo:models/edges \\
        --scenarios straight,turn,intersection --episodes 20 --seed 0 --json out.json --plots out/
        [--pid-FIELD VALUE ...]   # the PID controllers' gains, agents.pid.PIDGains
        [--env-version N]         # an older env version (default: the newest, mine_nav_env.ENV_ID)

Per scenario and controller: success rate (goal without collision), collision rate, lateral
error RMS and max (m), heading error RMS (deg), minimum wall clearance (m), mean speed (m/s),
time to goal (s, successful episodes), articulation effort (mean |steering action|: the
articulation rate, or the angle with ``steering='angle'``) and articulation rate (mean |rate
commanded| / the rate limit, whichever the steering: how hard the joint is driven).
Episode i of every controller uses ``reset(seed=seed + i)``, so all see the same roadways.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import mine_nav_env
from mine_nav_common.options import add_config_arguments, config_from_arguments
from mine_nav_env import ENV_ID, FAMILIES
from mine_nav_env.config import VERSIONS

from .pid import OracleFollower, PIDFollower, PIDGains

METRICS = (
    "success_rate",
    "collision_rate",
    "lateral_rms",
    "lateral_max",
    "heading_rms_deg",
    "min_clearance",
    "mean_speed",
    "time_to_goal",
    "articulation_effort",
    "articulation_rate",
)


@dataclass
class Controller:
    """A named policy: ``reset()`` per episode and ``act(obs, info) -> action``."""

    name: str
    observation: str
    reset: Callable[[], None]
    act: Callable[[np.ndarray, dict], np.ndarray]
    env_options: dict[str, Any] = field(default_factory=dict)
    """Env options it must drive with (a PPO policy's ``LoadedPolicy.env_options``)."""


def make_controller(
    spec: str, env: gym.Env | None, pid_gains: PIDGains | None = None, policy_env_id: str | None = None
) -> Controller:
    """``pid``, ``pid-left``, ``pid-right`` (with ``pid_gains``, else the defaults for the env's
    observation, ``PIDFollower.for_config``; they read what the env gives), ``oracle`` (which
    need the env) or ``ppo:PATH`` (a policy trained on ``policy_env_id``; None: on the version of
    ``env``, else the newest)."""
    if spec in ("pid", "pid-centre", "pid-left", "pid-right"):
        mode = spec.split("-")[1] if "-" in spec else "centre"
        pid = PIDFollower.for_env(env, pid_gains, mode=mode)
        return Controller(spec, env.unwrapped.config.observation.value, pid.reset, lambda obs, info: pid.act(obs))
    if spec == "oracle":
        oracle = OracleFollower.for_env(env)
        return Controller(spec, "edges", oracle.reset, oracle.act_info)
    if spec.startswith("ppo:"):
        from .ppo import load_policy

        if policy_env_id is None:
            policy_env_id = ENV_ID if env is None else mine_nav_env.config.env_id(env.unwrapped.version)
        policy = load_policy(spec[4:], policy_env_id)
        leaf = spec[4:].rstrip("/").split("/")[-1]
        name = {"final": f"ppo-{policy.observation}", "best": f"ppo-{policy.observation}-best"}.get(
            leaf, f"ppo:{Path(spec[4:]).name}"
        )
        driver = policy.driver()
        return Controller(name, policy.observation, driver.reset, lambda obs, info: driver.act(obs), policy.env_options)
    raise ValueError(f"unknown controller {spec!r}; valid: pid, pid-left, pid-right, oracle, ppo:PATH")


def run_episode(env: gym.Env, ctrl: Controller, seed: int) -> dict[str, Any]:
    obs, info = env.reset(seed=seed)
    ctrl.reset()
    lat, head, speed, effort, rate, clearance, path = [], [], [], [], [], [], [info["pose"][:2]]
    while True:
        action = ctrl.act(obs, info)
        obs, _, term, trunc, info = env.step(action)
        lat.append(info["lateral_error"])
        head.append(info["heading_error"])
        speed.append(info["speed"])
        effort.append(abs(float(action[0])))
        rate.append(math.sqrt(info["reward_terms"]["effort"]))  # the term is (rate command / limit)^2
        clearance.append(info["clearance"])
        path.append(info["pose"][:2])
        if term or trunc:
            break
    return {
        "success": bool(info["success"]),
        "collision": bool(info["collision"]),
        "off_route": bool(info["off_route"]),
        "lateral_rms": float(np.sqrt(np.mean(np.square(lat)))),
        "lateral_max": float(np.max(np.abs(lat))),
        "heading_rms_deg": float(np.degrees(np.sqrt(np.mean(np.square(head))))),
        "min_clearance": float(np.min(clearance)),
        "mean_speed": float(np.mean(speed)),
        "time": float(info["time"]),
        "articulation_effort": float(np.mean(effort)),
        "articulation_rate": float(np.mean(rate)),
        "path": np.array(path),
    }


def summarise(episodes: list[dict[str, Any]]) -> dict[str, float]:
    ok = [e for e in episodes if e["success"]]
    return {
        "episodes": len(episodes),
        "success_rate": float(np.mean([e["success"] for e in episodes])),
        "collision_rate": float(np.mean([e["collision"] for e in episodes])),
        "lateral_rms": float(np.sqrt(np.mean([e["lateral_rms"] ** 2 for e in episodes]))),
        "lateral_max": float(np.max([e["lateral_max"] for e in episodes])),
        "heading_rms_deg": float(np.sqrt(np.mean([e["heading_rms_deg"] ** 2 for e in episodes]))),
        "min_clearance": float(np.min([e["min_clearance"] for e in episodes])),
        "mean_speed": float(np.mean([e["mean_speed"] for e in episodes])),
        "time_to_goal": float(np.mean([e["time"] for e in ok])) if ok else math.nan,
        "articulation_effort": float(np.mean([e["articulation_effort"] for e in episodes])),
        "articulation_rate": float(np.mean([e["articulation_rate"] for e in episodes])),
    }


def evaluate(
    controllers: Sequence[str],
    scenarios: Sequence[str],
    episodes: int,
    seed: int,
    plots: Path | None = None,
    progress: bool = True,
    env_kwargs: dict[str, Any] | None = None,
    pid_gains: PIDGains | None = None,
    env_id: str = ENV_ID,
) -> dict[str, dict[str, dict[str, float]]]:
    """Results[scenario][controller] = summary; writes one trajectory plot per scenario.
    ``env_kwargs``: env options for every controller (e.g. ``{"roadway": {"exit_widening": 0}}``);
    ``pid_gains``: the PID controllers' (a residual policy brings the gains it was trained with);
    ``env_id``: the env version driven (a PPO policy must have been trained on it)."""
    env_kwargs = env_kwargs or {}
    results: dict[str, dict[str, dict[str, float]]] = {}
    total = len(scenarios) * len(controllers) * episodes
    bar = tqdm(total=total, desc="evaluating", disable=not progress)
    for scenario in scenarios:
        label = Path(scenario).stem if scenario not in FAMILIES else scenario
        driven: list[tuple[str, str, list[dict[str, Any]]]] = []  # (name, spec, episodes)
        first_scenario = None
        for spec in controllers:
            # a PPO policy brings its own observation mode; the PID reads "both" (the raw scan at
            # junctions), the oracle the edges
            env = None
            if not spec.startswith("ppo:"):
                observation = "both" if spec.startswith("pid") else "edges"
                env = gym.make(env_id, scenario=scenario, **{"observation": observation, **env_kwargs})
            ctrl = make_controller(spec, env, pid_gains, env_id)
            if env is None:
                options = {**env_kwargs, **ctrl.env_options}
                env = gym.make(env_id, scenario=scenario, observation=ctrl.observation, **options)
            eps = []
            for i in range(episodes):
                eps.append(run_episode(env, ctrl, seed + i))
                if i == 0:
                    first_scenario = env.unwrapped.scenario
                bar.update()
            driven.append((ctrl.name, spec, eps))
            env.close()
        names = [n for n, _, _ in driven]
        # controllers of one name (two ppo-edges policies, say) are told apart by their specs
        named = {(n if names.count(n) == 1 else f"{n} ({spec})"): eps for n, spec, eps in driven}
        results[label] = {name: summarise(eps) for name, eps in named.items()}
        paths = {name: [eps[0]["path"]] for name, eps in named.items()}
        if plots is not None and first_scenario is not None:
            plot_trajectories(first_scenario, paths, plots / f"trajectories_{label}.png", label)
    bar.close()
    return results


def plot_trajectories(
    scenario: mine_nav_env.Scenario, paths: dict[str, list[np.ndarray]], out: Path, title: str
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 7))
    segs = scenario.wall_segments()
    ax.plot(segs[:, [0, 2]].T, segs[:, [1, 3]].T, color="0.3", lw=1.2)
    ax.plot(*scenario.route.T, "--", color="0.6", lw=1, label="route")
    for name, ps in paths.items():
        for p in ps:
            ax.plot(p[:, 0], p[:, 1], lw=1.8, label=name)
            ax.plot(*p[-1], "x", color=ax.lines[-1].get_color())
    ax.set_aspect("equal")
    ax.set_title(f"{title}: articulation-joint paths, episode 0 (x = end)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def markdown_table(results: dict[str, dict[str, dict[str, float]]]) -> str:
    head = [
        "scenario",
        "controller",
        "success",
        "collision",
        "lat RMS m",
        "lat max m",
        "head RMS deg",
        "min clear m",
        "speed m/s",
        "t goal s",
        "effort",
        "rate",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for scenario, ctrls in results.items():
        for name, r in ctrls.items():
            cells = [
                scenario,
                name,
                f"{100 * r['success_rate']:.0f} %",
                f"{100 * r['collision_rate']:.0f} %",
                f"{r['lateral_rms']:.2f}",
                f"{r['lateral_max']:.2f}",
                f"{r['heading_rms_deg']:.1f}",
                f"{r['min_clearance']:.2f}",
                f"{r['mean_speed']:.2f}",
                "-" if math.isnan(r["time_to_goal"]) else f"{r['time_to_goal']:.1f}",
                f"{r['articulation_effort']:.2f}",
                f"{r['articulation_rate']:.2f}",
            ]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(prog="python -m agents.evaluate", description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--controller",
        action="append",
        required=True,
        help="pid | pid-left | pid-right | oracle | ppo:PATH (repeatable)",
    )
    ap.add_argument("--scenarios", help=f"comma-separated families from {list(FAMILIES)}")
    ap.add_argument(
        "--scenario-file",
        action="extend",
        nargs="+",
        default=[],
        help="YAML/JSON scenario files (several at once, e.g. scenarios/*.yaml; repeatable)",
    )
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--plots", type=Path)
    ap.add_argument(
        "--env-kwargs",
        type=json.loads,
        default={},
        help='env options as JSON, e.g. \'{"roadway": {"exit_widening": 0}}\'',
    )
    ap.add_argument(
        "--env-version",
        type=int,
        choices=sorted(VERSIONS),
        help=f"the env version to drive (default: the newest, {ENV_ID}); a PPO policy must have been trained on it",
    )
    add_config_arguments(ap, PIDGains, "pid")
    args = ap.parse_args(argv)
    try:
        gains = config_from_arguments(args, PIDGains, "pid")
    except (TypeError, ValueError) as exc:
        ap.error(str(exc))
    scenarios = [s for s in (args.scenarios or "").split(",") if s] + list(args.scenario_file)
    if not scenarios:
        ap.error("give --scenarios and/or --scenario-file")
    bad = [s for s in (args.scenarios or "").split(",") if s and s not in FAMILIES]
    if bad:
        ap.error(f"unknown scenario families {bad}; valid: {list(FAMILIES)}")
    if args.episodes < 1:
        ap.error("--episodes must be >= 1")
    for f in args.scenario_file:
        mine_nav_env.load_scenario(f)  # one clear error before any work
    version = mine_nav_env.config.env_id(args.env_version)
    try:
        gym.make(version, **args.env_kwargs)
    except (TypeError, ValueError) as exc:
        ap.error(f"--env-kwargs: {exc}")
    from .ppo import PolicyFileError, load_policy

    for spec in args.controller:
        if spec.startswith("ppo:"):
            try:
                load_policy(spec[4:], version)
            except PolicyFileError as exc:
                ap.error(f"{exc} (--env-version drives an older version)")
    results = evaluate(
        args.controller,
        scenarios,
        args.episodes,
        args.seed,
        args.plots,
        env_kwargs=args.env_kwargs,
        pid_gains=gains,
        env_id=version,
    )
    print(markdown_table(results))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"episodes": args.episodes, "seed": args.seed, "results": results}, indent=1))
    return results


if __name__ == "__main__":
    main()
