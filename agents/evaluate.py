"""Scripted evaluation of controllers on scenario families or files.

    python -m agents.evaluate --controller pid --controller oracle --controller ppo:models/scan \\
        --scenarios straight,turn,intersection --episodes 20 --seed 0 --json out.json --plots out/
        [--workers N]             # processes (default: every core); the results do not depend on it
        [--pid-FIELD VALUE ...]   # the PID controllers' gains, agents.pid.PIDGains
        [--env-version N]         # an older env version (default: the newest, mine_nav_env.ENV_ID)

Per scenario and controller: how the episodes ended (``OUTCOMES``: success, collision, off route
or a wrong branch, stall, timeout), lateral error RMS and max (m), heading error RMS (deg),
minimum wall clearance (m), mean speed (m/s), time to goal (s, successful episodes),
articulation effort (mean |steering action|: the articulation rate, or the angle with
``steering='angle'``) and articulation rate (mean |rate commanded| / the rate limit, whichever
the steering: how hard the joint is driven). Given more than one scenario file, a row ``all
files`` pools their episodes. Episode i of every controller uses ``reset(seed=seed + i)``, so all
see the same roadways.
"""

from __future__ import annotations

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
from mine_nav_common.atomic import write_text
from mine_nav_common.cli import ArgumentParser, nearest
from mine_nav_common.options import add_config_arguments, config_from_arguments
from mine_nav_common.parallel import default_workers, run_tasks
from mine_nav_env import ENV_ID, FAMILIES
from mine_nav_env.config import VERSIONS

from .oracle import OracleFollower
from .pid import EDGES_ONLY, PIDFollower, PIDGains

OUTCOMES = ("success", "collision", "off_route", "stall", "timeout")
"""How an episode ends, one of these: the goal; wall contact; the joint more than
``task.max_route_deviation`` from the route (a wrong branch, or off the roadway); a stall
truncation (less than 1 m of progress in ``task.stall_time``); the time limit."""

METRICS = (
    *(f"{o}_rate" for o in OUTCOMES),
    "lateral_rms",
    "lateral_max",
    "heading_rms_deg",
    "min_clearance",
    "mean_speed",
    "time_to_goal",
    "articulation_effort",
    "articulation_rate",
)

CONTROLLERS = ("pid", "pid-left", "pid-right", "pid-classic", "oracle", "ppo:PATH")
"""The controller specs ``make_controller`` takes."""

ALL_FILES = "all files"
"""The row that pools every scenario file's episodes (``pooled``)."""

HELD_OUT_FAMILIES = tuple(f for f in FAMILIES if f != "mixed")
"""The families of tier 1 (``mixed`` is made of their pieces)."""
HELD_OUT_SEED = 4000
"""Tier 1's first seed: training and tuning draw roadways from seeds below it and from 10000 on."""
TIERS = ("families", "validation", "test")
"""The tiers by name (``tier``): the held-out families, the validation files, the test files."""


@dataclass(frozen=True)
class Tier:
    """A set of scenarios judged together: its name, the scenarios, episodes each and the first seed."""

    name: str
    scenarios: tuple[str, ...]
    episodes: int
    seed: int

    @property
    def files(self) -> bool:
        return all(s not in FAMILIES for s in self.scenarios)


def tier(name: str, episodes: int | None = None, scenario_dir: Path = Path("scenarios")) -> Tier:
    """A tier by name: ``families`` (tier 1: ``HELD_OUT_FAMILIES``, 100 episodes, seeds 4000+),
    ``validation`` (``scenario_dir/*.yaml``, 10 episodes, seeds 0+) or ``test``
    (``scenario_dir/test/*.yaml``, likewise); ``episodes`` overrides the default."""
    if name not in TIERS:
        raise ValueError(f"unknown tier {name!r}; valid: {list(TIERS)}")
    if name == "families":
        return Tier(name, HELD_OUT_FAMILIES, episodes or 100, HELD_OUT_SEED)
    folders = {"validation": scenario_dir, "test": scenario_dir / "test"}
    files = tuple(str(p) for p in sorted(folders[name].glob("*.yaml")))
    if not files:
        raise ValueError(f"tier {name!r}: no scenario files in {folders[name]} (run from the project's folder)")
    return Tier(name, files, episodes or 10, 0)


def evaluate_tier(t: Tier, controllers: Sequence[str], **kwargs: Any) -> dict[str, dict[str, dict[str, float]]]:
    """``evaluate`` on a tier; a file tier's results end with the ``ALL_FILES`` row."""
    results = evaluate(controllers, list(t.scenarios), t.episodes, t.seed, **kwargs)
    if t.files and len(t.scenarios) > 1:
        results[ALL_FILES] = pooled(results)
    return results


@dataclass
class Controller:
    """A named policy: ``reset()`` per episode and ``act(obs, info) -> action``."""

    name: str
    observation: str
    reset: Callable[[], None]
    act: Callable[[np.ndarray, dict], np.ndarray]
    env_options: dict[str, Any] = field(default_factory=dict)
    """Env options it must drive with (a PPO policy's ``LoadedPolicy.env_options``)."""


def controller_name(spec: str, observation: str | None = None) -> str:
    """A controller's name in tables: its spec, or for a policy directory named ``final`` or
    ``best`` ``ppo-OBSERVATION`` (``-best``; the observation from its ``meta.json`` unless
    given), else ``ppo:DIRECTORY``; for several policies driven together, the first's name
    and ``-median-of-N``."""
    if not spec.startswith("ppo:"):
        return spec
    if "," in spec:
        paths = spec[4:].split(",")
        return f"{controller_name('ppo:' + paths[0], observation)}-median-of-{len(paths)}"
    path = Path(spec[4:])
    directory = path.parent if path.suffix == ".zip" else path
    if directory.name in ("final", "best") and observation is None:
        meta = directory / "meta.json"
        observation = json.loads(meta.read_text()).get("observation", "edges") if meta.is_file() else "edges"
    return {"final": f"ppo-{observation}", "best": f"ppo-{observation}-best"}.get(
        directory.name, f"ppo:{directory.name}"
    )


def make_controller(
    spec: str, env: gym.Env | None, pid_gains: PIDGains | None = None, policy_env_id: str | None = None
) -> Controller:
    """``pid``, ``pid-left``, ``pid-right`` (with ``pid_gains``, else the defaults for the env's
    observation, ``PIDFollower.for_config``; they read what the env gives), ``pid-classic`` (the
    classic follower on the edges alone, ``EDGES_ONLY``), ``oracle`` (which need the env) or
    ``ppo:PATH`` (a policy trained on ``policy_env_id``; None: on the version of ``env``, else the
    newest; ``ppo:PATH,PATH,...``: several, driven by the median of their actions, ``MedianDriver``)."""
    if spec == "pid-classic":
        pid = PIDFollower.for_env(env, EDGES_ONLY)
        return Controller(spec, env.unwrapped.config.observation.value, pid.reset, lambda obs, info: pid.act(obs))
    if spec in ("pid", "pid-centre", "pid-left", "pid-right"):
        mode = spec.split("-")[1] if "-" in spec else "centre"
        pid = PIDFollower.for_env(env, pid_gains, mode=mode)
        return Controller(spec, env.unwrapped.config.observation.value, pid.reset, lambda obs, info: pid.act(obs))
    if spec == "oracle":
        oracle = OracleFollower.for_env(env)
        return Controller(spec, "edges", oracle.reset, oracle.act_info)
    if spec.startswith("ppo:"):
        from .policy import MedianDriver, load_policies

        if policy_env_id is None:
            policy_env_id = ENV_ID if env is None else mine_nav_env.config.env_id(env.unwrapped.version)
        policies = load_policies(spec[4:], policy_env_id)
        policy = policies[0]
        driver = policy.driver() if len(policies) == 1 else MedianDriver(policies)
        name = controller_name(spec, policy.observation)
        return Controller(name, policy.observation, driver.reset, lambda obs, info: driver.act(obs), policy.env_options)
    raise ValueError(f"unknown controller {spec!r}; valid: {', '.join(CONTROLLERS)}")


def outcome(info: dict[str, Any]) -> str:
    """How an episode ended (one of ``OUTCOMES``), from its last info."""
    if info["success"]:
        return "success"
    if info["collision"]:
        return "collision"
    if info["off_route"]:
        return "off_route"
    return "stall" if info["stalled"] else "timeout"


def run_episode(env: gym.Env, ctrl: Controller, seed: int) -> dict[str, Any]:
    """One episode of ``ctrl`` from ``env.reset(seed=seed)``: how it ended and its metrics."""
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
        "outcome": outcome(info),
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
    """The metrics (``METRICS``) over episodes: the share ending each way, the RMS errors over the
    episodes, the least clearance, and means of speed, articulation and (successful) time."""
    ok = [e for e in episodes if e["success"]]
    return {
        "episodes": len(episodes),
        **{f"{o}_rate": float(np.mean([e["outcome"] == o for e in episodes])) for o in OUTCOMES},
        "lateral_rms": float(np.sqrt(np.mean([e["lateral_rms"] ** 2 for e in episodes]))),
        "lateral_max": float(np.max([e["lateral_max"] for e in episodes])),
        "heading_rms_deg": float(np.sqrt(np.mean([e["heading_rms_deg"] ** 2 for e in episodes]))),
        "min_clearance": float(np.min([e["min_clearance"] for e in episodes])),
        "mean_speed": float(np.mean([e["mean_speed"] for e in episodes])),
        "time_to_goal": float(np.mean([e["time"] for e in ok])) if ok else math.nan,
        "articulation_effort": float(np.mean([e["articulation_effort"] for e in episodes])),
        "articulation_rate": float(np.mean([e["articulation_rate"] for e in episodes])),
    }


def pooled(results: dict[str, dict[str, dict[str, float]]]) -> dict[str, dict[str, float]]:
    """Each controller's metrics over every episode of ``results`` (scenario -> controller ->
    ``summarise``), as if they were one set: rates and means weighted by episodes, RMS errors over
    all episodes, the least clearance, the mean time of every successful episode."""
    out: dict[str, dict[str, float]] = {}
    for name in dict.fromkeys(n for r in results.values() for n in r):
        rows = [r[name] for r in results.values() if name in r]
        n = np.array([r["episodes"] for r in rows], dtype=float)

        def mean(key: str, square: bool = False, rows: list = rows, n: np.ndarray = n) -> float:
            v = np.array([r[key] for r in rows], dtype=float)
            return float(np.sqrt(n @ v**2 / n.sum())) if square else float(n @ v / n.sum())

        wins = n * np.array([r["success_rate"] for r in rows])
        times = np.nan_to_num(np.array([r["time_to_goal"] for r in rows], dtype=float))
        out[name] = {
            "episodes": int(n.sum()),
            **{f"{o}_rate": mean(f"{o}_rate") for o in OUTCOMES},
            "lateral_rms": mean("lateral_rms", square=True),
            "lateral_max": float(max(r["lateral_max"] for r in rows)),
            "heading_rms_deg": mean("heading_rms_deg", square=True),
            "min_clearance": float(min(r["min_clearance"] for r in rows)),
            "mean_speed": mean("mean_speed"),
            "time_to_goal": float(wins @ times / wins.sum()) if wins.sum() > 0 else math.nan,
            "articulation_effort": mean("articulation_effort"),
            "articulation_rate": mean("articulation_rate"),
        }
    return out


def label(scenario: str) -> str:
    """A scenario's name in tables: the family, or the file's stem."""
    return scenario if scenario in FAMILIES else Path(scenario).stem


Task = tuple[int, int, int, int]
"""(scenario index, controller index, first episode, end episode)."""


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
    workers: int = 1,
) -> dict[str, dict[str, dict[str, float]]]:
    """Results[scenario][controller] = summary; writes one trajectory plot per scenario.

    ``env_kwargs``: env options for every controller (e.g. ``{"roadway": {"exit_widening": 0}}``);
    ``pid_gains``: the PID controllers' (a residual policy brings the gains it was trained with);
    ``env_id``: the env version driven (a PPO policy must have been trained on it); ``workers``:
    processes the episodes are spread over. The results do not depend on it: episode i of every
    controller is ``reset(seed=seed + i)``, on an env and a controller of its own process.
    """
    env_kwargs = env_kwargs or {}
    drivers: dict[tuple[int, int], tuple[gym.Env, Controller]] = {}  # each process builds its own

    def driver(si: int, ci: int) -> tuple[gym.Env, Controller]:
        if (si, ci) not in drivers:
            scenario, spec = scenarios[si], controllers[ci]
            # a PPO policy brings its own observation mode; the PID reads "both" (the raw scan at
            # junctions), the oracle the edges
            env = None
            if not spec.startswith("ppo:"):
                observation = "both" if spec.startswith("pid") and spec != "pid-classic" else "edges"
                env = gym.make(env_id, scenario=scenario, **{"observation": observation, **env_kwargs})
            ctrl = make_controller(spec, env, pid_gains, env_id)
            if env is None:
                options = {**env_kwargs, **ctrl.env_options}
                env = gym.make(env_id, scenario=scenario, observation=ctrl.observation, **options)
            drivers[si, ci] = env, ctrl
        return drivers[si, ci]

    def run(task: Task) -> tuple[list[dict[str, Any]], Any]:
        si, ci, first, end = task
        env, ctrl = driver(si, ci)
        eps = [run_episode(env, ctrl, seed + i) for i in range(first, end)]
        return eps, env.unwrapped.scenario if first == 0 else None

    def describe(task: Task) -> str:
        si, ci, first, end = task
        seeds = f"seed {seed + first}" if end == first + 1 else f"seeds {seed + first}-{seed + end - 1}"
        return f"{controllers[ci]} on {label(scenarios[si])}, episodes {first}-{end - 1} ({seeds})"

    # chunks of episodes, so that each process builds a (scenario, controller) only a few times
    chunk = max(1, math.ceil(episodes / (4 * workers))) if workers > 1 else episodes
    tasks = [
        (si, ci, first, min(first + chunk, episodes))
        for si in range(len(scenarios))
        for ci in range(len(controllers))
        for first in range(0, episodes, chunk)
    ]
    bar = tqdm(total=len(scenarios) * len(controllers) * episodes, desc="evaluating", disable=not progress)
    done = run_tasks(run, tasks, workers, describe, on_result=lambda task, r: bar.update(len(r[0])))
    bar.close()
    for env, _ in drivers.values():
        env.close()
    results: dict[str, dict[str, dict[str, float]]] = {}
    for si, scenario in enumerate(scenarios):
        driven: list[tuple[str, str, list[dict[str, Any]]]] = []  # (name, spec, episodes)
        first_scenario = None
        for ci, spec in enumerate(controllers):
            parts = [(task[2], r) for task, r in zip(tasks, done, strict=True) if task[:2] == (si, ci)]
            eps = [e for _, (chunk_eps, _) in sorted(parts, key=lambda p: p[0]) for e in chunk_eps]
            first_scenario = first_scenario or next(sc for first, (_, sc) in parts if first == 0)
            driven.append((controller_name(spec), spec, eps))
        names = [n for n, _, _ in driven]
        # controllers of one name (two ppo-scan policies, say) are told apart by their specs
        named = {(n if names.count(n) == 1 else f"{n} ({spec})"): eps for n, spec, eps in driven}
        results[label(scenario)] = {name: summarise(eps) for name, eps in named.items()}
        if plots is not None:
            paths = {name: [eps[0]["path"]] for name, eps in named.items()}
            plot_trajectories(first_scenario, paths, plots / f"trajectories_{label(scenario)}.png", label(scenario))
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


TABLE_COLUMNS = (
    ("success", "success_rate", "{:.0%}"),
    ("collision", "collision_rate", "{:.0%}"),
    ("off route", "off_route_rate", "{:.0%}"),
    ("stall", "stall_rate", "{:.0%}"),
    ("timeout", "timeout_rate", "{:.0%}"),
    ("lat RMS m", "lateral_rms", "{:.2f}"),
    ("min clear m", "min_clearance", "{:.2f}"),
    ("speed m/s", "mean_speed", "{:.2f}"),
    ("t goal s", "time_to_goal", "{:.1f}"),
    ("artic. rate", "articulation_rate", "{:.2f}"),
)
"""The columns of ``markdown_table``: heading, metric, format (``results.json`` has every metric)."""


def markdown_table(results: dict[str, dict[str, dict[str, float]]]) -> str:
    """A row per scenario and controller: how the episodes ended and the main metrics."""
    head = ["scenario", "controller", *(h for h, _, _ in TABLE_COLUMNS)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for scenario, ctrls in results.items():
        for name, r in ctrls.items():
            cells = [
                "-" if isinstance(r[key], float) and math.isnan(r[key]) else fmt.format(r[key])
                for _, key, fmt in TABLE_COLUMNS
            ]
            lines.append(
                "| " + " | ".join([f"**{scenario}**" if scenario == ALL_FILES else scenario, name, *cells]) + " |"
            )
    return "\n".join(lines).replace("%", " %")


def main(argv: list[str] | None = None, prog: str | None = None) -> dict:
    ap = ArgumentParser(prog=prog or "python -m agents.evaluate", description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--controller",
        action="append",
        required=True,
        help=f"{' | '.join(CONTROLLERS)} (repeatable): the PID follower with every part (pid; on a side wall: "
        "pid-left, pid-right), the classic edges-only follower, the ground-truth oracle, a saved policy "
        "(ppo:PATH,PATH,...: several, e.g. a recipe's seeds, driven by the median of their actions)",
    )
    ap.add_argument("--scenarios", help=f"comma-separated families from {list(FAMILIES)}")
    ap.add_argument(
        "--scenario-file",
        action="extend",
        nargs="+",
        default=[],
        help="YAML/JSON scenario files (several at once, e.g. scenarios/*.yaml; repeatable)",
    )
    ap.add_argument(
        "--tier",
        action="append",
        default=[],
        choices=TIERS,
        help="judge on a tier by name (repeatable), each with its own seeds: families (the held-out seeds "
        f"{HELD_OUT_SEED}+ of every family), validation (scenarios/*.yaml), test (scenarios/test/*.yaml)",
    )
    ap.add_argument("--episodes", type=int, help="episodes per scenario (default: 10; a tier's own: families 100)")
    ap.add_argument("--seed", type=int, default=0, help="the first episode's seed (tiers have their own)")
    ap.add_argument("--workers", type=int, default=default_workers(), help="processes the episodes are spread over")
    ap.add_argument("--json", type=Path, help="write the results here (a temporary file renamed when complete)")
    ap.add_argument("--plots", type=Path, help="write a trajectory plot per scenario into this folder")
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
    if not scenarios and not args.tier:
        ap.error("give --scenarios, --scenario-file and/or --tier")
    if scenarios and args.tier:
        ap.error("give --tier alone, or --scenarios / --scenario-file")
    bad = [s for s in (args.scenarios or "").split(",") if s and s not in FAMILIES]
    if bad:
        ap.error(f"unknown scenario family {bad[0]!r}{nearest(bad[0], FAMILIES)}; valid: {', '.join(FAMILIES)}")
    names = [c for c in CONTROLLERS if c != "ppo:PATH"]
    for spec in args.controller:
        if spec not in names and not spec.startswith("ppo:"):
            ap.error(f"unknown controller {spec!r}{nearest(spec, names)}; valid: {', '.join(CONTROLLERS)}")
    if args.episodes is not None and args.episodes < 1:
        ap.error("--episodes must be >= 1")
    try:
        tiers = [tier(name, args.episodes) for name in args.tier]
    except ValueError as exc:
        ap.error(str(exc))
    if args.workers < 1:
        ap.error("--workers must be >= 1")
    for f in [*args.scenario_file, *(s for t in tiers if t.files for s in t.scenarios)]:
        mine_nav_env.load_scenario(f)  # one clear error before any work
    version = mine_nav_env.config.env_id(args.env_version)
    try:
        gym.make(version, **args.env_kwargs)
    except (TypeError, ValueError) as exc:
        ap.error(f"--env-kwargs: {exc}")
    from .policy import PolicyFileError, load_policies

    for spec in args.controller:
        if spec.startswith("ppo:"):
            try:
                load_policies(spec[4:], version)
            except PolicyFileError as exc:
                ap.error(f"{exc} (--env-version drives an older version)")
            except ValueError as exc:
                ap.error(str(exc))
    options = {"env_kwargs": args.env_kwargs, "pid_gains": gains, "env_id": version, "workers": args.workers}
    if tiers:
        by_tier = {}
        for t in tiers:
            plots = args.plots / t.name if args.plots else None
            by_tier[t.name] = {
                "episodes": t.episodes, "seed": t.seed, "results": evaluate_tier(t, args.controller, plots=plots, **options)
            }  # fmt: skip
            print(f"\n{t.name}: {t.episodes} episodes per scenario, seeds {t.seed}+\n")
            print(markdown_table(by_tier[t.name]["results"]))
        if args.json:
            write_text(args.json, json.dumps({"tiers": by_tier}, indent=1))
        return by_tier
    episodes = args.episodes or 10
    results = evaluate(args.controller, scenarios, episodes, args.seed, args.plots, **options)
    if len(args.scenario_file) > 1:
        results[ALL_FILES] = pooled({label(f): results[label(f)] for f in args.scenario_file})
    print(markdown_table(results))
    if args.json:
        write_text(args.json, json.dumps({"episodes": episodes, "seed": args.seed, "results": results}, indent=1))
    return results


if __name__ == "__main__":
    main()
