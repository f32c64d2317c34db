"""Train a PPO navigation policy on MineNav and compare it with the PID follower.

``python train.py`` (the main job) and ``mine-nav train`` / ``mine-nav compare`` run this module.

    python train.py                      # the main job: PPO from scratch on the scan, then the report
    python train.py --timesteps 3000000 --seed 1
    python train.py --observation edges  # on the edge features instead
    python train.py --policy dagger      # PPO fine-tunes a DAgger clone of the PID instead
    python train.py --policy residual --observation edges   # a correction to the PID's action
    python train.py --resume runs/scan-s0   # go on from its newest checkpoint, to --timesteps in all
    python train.py compare --seeds 0,1,2,3,4 --timesteps 3000000   # edges vs scan, every tier

By default (``--policy scratch``) PPO learns from a random start on every generated family, the
shapes randomised as ``MineNav-v5`` lays them and the lidar's noise drawn per episode; the
``scenarios/`` files are never trained on: they are the validation set (and ``scenarios/test/``
the test set). ``--policy dagger`` fine-tunes a DAgger clone of the PID follower; ``--policy
residual`` (``edges`` only) learns a correction to the PID's action, first fitted by DAgger to the
oracle's corrections. ``compare`` trains each observation with the same settings and seeds and
reports every tier, the interquartile mean over seeds with 95 % bootstrap intervals. Outputs go to
``runs/<name>/``: TensorBoard logs (``tb/``), checkpoints, ``best/``, ``final/``,
``eval_curve.json`` (``dagger.json`` with DAgger), and ``report.md`` with the tiers' tables and
trajectory plots.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

from mine_nav_common.atomic import write_text
from mine_nav_common.cli import ArgumentParser
from mine_nav_common.options import merge_options
from mine_nav_common.parallel import default_workers
from mine_nav_env import FAMILIES

DEFAULT_TIMESTEPS = {"scratch": 1_000_000, "dagger": 300_000, "residual": 300_000}
"""Env steps of a run by policy (after DAgger for ``dagger`` and ``residual``): the main job's."""
SCRATCH_N_ENVS = 16
SCRATCH_SCENARIOS = ",".join(FAMILIES)
"""``--policy scratch`` trains on every family, one drawn per episode (``mixed``: pieces of all)."""
SCRATCH_LIDAR_NOISE = {"range_sigma": [0.005, 0.03], "dropout_prob": [0.0, 0.05], "dust_prob": [0.0, 0.01]}
"""... with the lidar's noise drawn per episode in these ranges (``LidarNoiseConfig``): the
presets' range noise (0.008-0.03 m), some dropouts and dust."""
SCRATCH_EVAL = (250_000, 20)
"""``--policy scratch``'s evaluation: every this many steps (at most a quarter of the run), this
many episodes (a run's ``best/`` is the policy of the best such evaluation)."""
SCRATCH_PPO = {
    "learning_rate": 3e-4,
    "lr_schedule": "linear",
    "n_steps": 256,
    "batch_size": 512,
    "use_sde": True,
    "sde_sample_freq": 16,
    "log_std_init": -2.0,
    "start_along_route": 0.5,
    "mirror_turn": "right",
    "mirror_straight": "open_side",
    "training_only_env_kwargs": {"lidar_noise": SCRATCH_LIDAR_NOISE},
}
"""``--policy scratch``'s PPOConfig defaults (``PPOConfig``'s own are for fine-tuning an imitation):
the settings of the from-scratch runs in the README. ``mirror_straight`` 'open_side' compares the
scan's two halves, so ``edges`` runs keep the latch."""
SCRATCH_ENV = {"steering": "rate", "vehicle": {"max_speed": 2.5}, "reward": {"effort": 0.1}}
"""... and its env options, under those of ``--ppo-env-kwargs`` or the config file (which update
them field by field): the articulation rate commanded (as the PID does: commanding the angle, a
policy drove the joint at its rate limit), a top speed of 2.5 m/s, the PID's cruise speed (the
policy drives, and is evaluated on, that machine: ``agents.policy.INTERFACE_OPTIONS``), and five times
the default effort weight, which prices that rate (``docs/training.md``)."""
SCRATCH_SCAN_ENV = {"scan_state": True}
"""... and for ``scan`` runs also these: the scan followed by the loader's speed, articulation and
route command, which the ``edges`` observation carries."""


def _ppo_config(ppo: Any, observation: str, policy: str) -> Any:
    """The command line's PPOConfig for a run on ``observation``: a ``scan`` run from scratch sees
    ``SCRATCH_SCAN_ENV`` (and its mirror, like ``edges``, which keeps the latch while the command
    is straight on); other ``scan`` runs have no route command to mirror by."""
    if observation == "edges":
        return dataclasses.replace(ppo, mirror_straight="latch", mirror_margin=0.0) if policy == "scratch" else ppo
    if policy == "scratch":
        return dataclasses.replace(ppo, env_kwargs={**SCRATCH_SCAN_ENV, **ppo.env_kwargs})
    return dataclasses.replace(ppo, mirror_turn="none")


def _scratch_ppo_defaults(args: argparse.Namespace, from_file: dict[str, Any]) -> dict[str, Any]:
    """``SCRATCH_PPO`` under the config file's PPO values; without a mirror, no ``mirror_straight``."""
    defaults = {**SCRATCH_PPO, **from_file}
    if (
        str(vars(args).get("ppo__mirror_turn", defaults["mirror_turn"])) == "none"
        and "mirror_straight" not in from_file
    ):
        del defaults["mirror_straight"]
    return defaults


def train_kwargs(args: argparse.Namespace, observation: str, seed: int, out: Path, policy: str) -> dict:
    """``agents.ppo.train``'s arguments for one run of the command line's settings."""
    return {
        "observation": observation,
        "scenario": args.scenarios.split(",") if "," in args.scenarios else args.scenarios,
        "total_timesteps": args.timesteps,
        "n_envs": args.n_envs,
        "vec_env": args.vec_env,
        "workers": args.workers,
        "seed": seed,
        "out_dir": out,
        "resume": args.resume,
        "eval_freq": args.eval_freq,
        "checkpoint_freq": args.checkpoint_freq,
        "eval_episodes": args.eval_episodes,
        "progress_bar": not args.no_progress,
        "config": _ppo_config(args.ppo, observation, policy),
        "pretrain": args.dagger if policy in ("dagger", "residual") else None,
        "residual": args.residual if policy == "residual" else None,
    }


def _train(args: argparse.Namespace, observation: str, seed: int, out: Path, policy: str | None = None) -> Path:
    from agents.ppo import train

    return train(**train_kwargs(args, observation, seed, out, policy or args.policy))


def finished_run(kwargs: dict[str, Any]) -> Path | None:
    """``out_dir/final`` when it holds a policy ``agents.ppo.train(**kwargs)`` would train (the same
    env ID, observation, roadways, seed, envs and configs) and its curve, trained to at least
    ``total_timesteps``; None when there is no finished policy there. Raises ``ExperimentError``
    naming the settings that differ when there is one of other settings."""
    from agents.ppo import policy_settings

    from .experiments import ExperimentError

    run = Path(kwargs["out_dir"])
    meta_file = run / "final" / "meta.json"
    if not (meta_file.is_file() and (run / "eval_curve.json").is_file()):
        return None
    meta = json.loads(meta_file.read_text())
    settings = ("observation", "scenario", "seed", "n_envs", "config", "pretrain", "residual")
    wanted = policy_settings(*(kwargs[k] for k in settings))
    wanted = json.loads(json.dumps(wanted, default=str))  # as meta.json writes them
    differ = sorted(k for k, v in wanted.items() if meta.get(k) != v)
    if meta.get("steps", 0) < kwargs["total_timesteps"]:
        differ.append(f"steps ({meta.get('steps', 0)} < {kwargs['total_timesteps']})")
    if differ:
        raise ExperimentError(
            f"{run} holds a run of other settings ({', '.join(differ)}): remove it or choose another --out/--name"
        )
    return run / "final"


def _evaluate(out: Path, controllers: list[str], args: argparse.Namespace, plots: bool = True) -> dict[str, dict]:
    """The controllers on the report's tiers (``--report-tiers``: tier 1's families at seeds 4000+,
    the validation files at seeds 0+, ``--report-episodes`` each); a trajectory plot per scenario
    under ``out/plots/TIER`` if ``plots``. Returns tier -> ``agents.evaluate`` results."""
    from agents.evaluate import Tier, evaluate_tier, tier

    out_tiers = {}
    for name in args.report_tiers:
        t = tier(name, args.report_episodes)
        if name == "families" and args.report_families:
            t = Tier(name, tuple(args.report_families.split(",")), t.episodes, t.seed)
        plot_dir = out / "plots" / name if plots else None
        out_tiers[name] = evaluate_tier(
            t, controllers, plots=plot_dir, progress=not args.no_progress, workers=args.eval_workers
        )
    return out_tiers


TIER_TITLES = {
    "families": "Tier 1: held-out seeds of every family (4000+)",
    "validation": "Tier 2: the validation files, scenarios/*.yaml (seeds 0+)",
    "test": "Tier 3: the test files, scenarios/test/*.yaml (seeds 0+)",
}


def _report(out: Path, tiers: dict[str, dict], args: argparse.Namespace, extra: str = "") -> str:
    """Write ``report.md`` (the command, a table per tier, ``extra``, the plots) and
    ``results.json``; returns the tables."""
    from agents.evaluate import markdown_table

    write_text(out / "results.json", json.dumps(tiers, indent=1))
    tables = "\n\n".join(
        f"{TIER_TITLES.get(t, t)}, {args.report_episodes} episodes each:\n\n{markdown_table(r)}"
        for t, r in tiers.items()
    )
    plots = "\n".join(
        f"![{p.parent.name} {p.stem}](plots/{p.parent.name}/{p.name})" for p in sorted((out / "plots").glob("*/*.png"))
    )
    report = f"# {out.name}\n\nCommand: `python {' '.join(sys.argv)}`\n\n{tables}\n\n{extra}\n{plots}\n"
    write_text(out / "report.md", report)
    return tables


def run_directory(resume: Path) -> Path:
    """The run a ``--resume`` path belongs to: the run directory itself, or the one holding the
    checkpoint (``RUN/checkpoints/ppo_N_steps.zip``) or the policy directory (``RUN/final``)."""
    resume = Path(resume)
    if resume.is_dir() and not (resume / "model.zip").is_file():
        return resume
    directory = resume.parent if resume.suffix == ".zip" else resume
    return directory.parent


def main_job(args: argparse.Namespace) -> None:
    name = args.name or f"{args.observation}-s{args.seed}"
    out = Path(args.out) / name
    if args.resume is not None and args.name is None:
        out = run_directory(args.resume)
    t0 = time.time()
    policy = _train(args, args.observation, args.seed, out)
    minutes = (time.time() - t0) / 60
    print(f"trained {args.timesteps} steps in {minutes:.1f} min -> {policy}")
    controllers = ["pid", "oracle", f"ppo:{policy}"]
    if args.policy == "scratch" and (out / "best" / "model.zip").is_file():
        controllers.append(f"ppo:{out / 'best'}")  # the policy of the best evaluation in training
    results = _evaluate(out, controllers, args)
    table = _report(out, results, args, f"Training: {args.timesteps} steps, {minutes:.1f} min.\n")
    print(table)
    print(f"\nreport: {out / 'report.md'}")


def _curves(dirs: list[Path]) -> tuple[list[int], dict[str, Any]]:
    """The evaluation points the runs share, and (seeds, points) arrays of success rate and return."""
    import numpy as np

    curves = [json.loads((d / "eval_curve.json").read_text()) for d in dirs]
    n = min(len(c) for c in curves)
    steps = [int(p["steps"]) for p in curves[0][:n]]
    return steps, {k: np.array([[p[k] for p in c[:n]] for c in curves]) for k in ("success_rate", "mean_return")}


def _ci(e: Any) -> str:
    return f"{e.value:.2f} [{e.low:.2f}, {e.high:.2f}]"


def curve_table(runs: dict[str, list[Path]]) -> str:
    """Markdown: at every evaluation point, each of the two groups' IQM success rate over seeds with
    its 95 % bootstrap interval, and the first minus the second with its interval (significant
    where it excludes 0). ``runs`` maps a group's name (``edges``, ``scan``) to its runs' directories."""
    from .statistics import iqm_difference, iqm_estimate

    if len(runs) != 2:
        raise ValueError(f"curve_table compares two groups of runs, got {len(runs)}: {list(runs)}")
    (name_a, dirs_a), (name_b, dirs_b) = runs.items()
    (steps, a), (_, b) = _curves(dirs_a), _curves(dirs_b)
    n = min(a["success_rate"].shape[1], b["success_rate"].shape[1])
    rows = [
        f"| steps | {name_a}: IQM success [95 % CI] | {name_b} | {name_a} - {name_b} | significant |",
        "|---|---|---|---|---|",
    ]
    for j in range(n):
        x, y = a["success_rate"][:, j], b["success_rate"][:, j]
        d = iqm_difference(x, y, seed=j)
        rows.append(
            f"| {steps[j]:,} | {_ci(iqm_estimate(x, j))} | {_ci(iqm_estimate(y, j))} | {_ci(d)} | "
            f"{'yes' if d.significant else 'no'} |"
        )
    return "\n".join(rows)


def plot_curves(runs: dict[str, list[Path]], path: Path, policy: str = "dagger", what: str | None = None) -> None:
    """Learning curves (success rate and return against PPO steps): the interquartile mean over
    seeds and its 95 % bootstrap confidence band. ``runs`` maps a group's name (an observation) to
    its runs' directories (each with ``eval_curve.json``); ``what`` names the comparison in the title
    (default: edge features vs raw scan)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from mine_nav_env import ENV_ID

    from .statistics import iqm_estimate

    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for (observation, dirs), colour in zip(runs.items(), colours[: len(runs)], strict=True):
        steps, values = _curves(dirs)
        for ax, key in zip(axs, ("success_rate", "mean_return"), strict=True):
            est = np.array([iqm_estimate(values[key][:, j], j) for j in range(len(steps))])
            ax.plot(steps, est[:, 0], color=colour, label=f"{observation} (IQM of {len(dirs)} seeds)")
            ax.fill_between(steps, est[:, 1], est[:, 2], color=colour, alpha=0.2, lw=0)
    axs[0].set_ylabel("evaluation success rate")
    axs[1].set_ylabel("evaluation return")
    for ax in axs:
        ax.set_xlabel("PPO steps after DAgger (0: the DAgger actor)" if policy == "dagger" else "PPO steps")
        ax.legend()
    start = "from scratch" if policy == "scratch" else "after DAgger"
    roadways = "junction-weighted roadways" if policy == "scratch" else "mixed roadways"
    what = what or "edge features vs raw scan"
    fig.suptitle(f"PPO {start} on {ENV_ID} ({roadways}): {what}; bands: 95 % bootstrap CI")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def compare(args: argparse.Namespace) -> None:
    """Edges vs scan over several seeds: learning curves (IQM and bootstrap bands), the per-point
    statistics and the final table."""
    out = Path(args.out) / (args.name or "compare")
    seeds = [int(s) for s in args.seeds.split(",")]
    finals: dict[str, list[Path]] = {"edges": [], "scan": []}
    if args.ray:
        from .experiments import compare as compare_on_ray

        finals = compare_on_ray(args, out, seeds, train_kwargs)
    else:
        from agents.ppo import train

        for seed in seeds:  # seed by seed, so that a stopped comparison leaves pairs of runs
            for observation in ("edges", "scan"):
                kwargs = train_kwargs(args, observation, seed, out / f"{observation}-s{seed}", args.policy)
                if (final := finished_run(kwargs)) is not None:
                    print(f"{observation}-s{seed}: reusing the finished run in {final.parent}")
                else:
                    if list((kwargs["out_dir"] / "checkpoints").glob("ppo_*_steps.zip")):
                        kwargs["resume"] = kwargs["out_dir"]  # stopped part-way: on from its newest checkpoint
                        print(f"{observation}-s{seed}: resuming the stopped run in {kwargs['out_dir']}")
                    final = train(**kwargs)
                finals[observation].append(final)
    dirs = {o: [p.parent for p in paths] for o, paths in finals.items()}
    plot_curves(dirs, out / "learning_curves.png", args.policy)
    curves = curve_table(dirs)
    (out / "curves.md").write_text(curves + "\n")
    controllers = ["pid", "oracle"] + [f"ppo:{finals[o][0]}" for o in finals]
    results = _evaluate(out, controllers, args)  # the baselines and seed 0's policies, with plots
    rates = {o: [_success(results, f"ppo-{o}")] for o in finals}
    for o, paths in finals.items():
        for path in paths[1:]:
            rates[o].append(_success(_evaluate(out, [f"ppo:{path}"], args, plots=False), f"ppo-{o}"))
    tables = []
    for name in results:
        baselines = {c: _success(results, c)[name] for c in ("pid", "oracle")}
        groups = {o: {sc: [r[name][sc] for r in rs] for sc in rs[0][name]} for o, rs in rates.items()}
        tables.append(
            f"{TIER_TITLES.get(name, name)}, {args.report_episodes} episodes each:\n\n{final_table(baselines, groups)}"
        )
    seeds = "\n\n".join(tables)
    write_text(out / "final.md", seeds + "\n")
    extra = (
        f"![learning curves](learning_curves.png)\n\nSuccess on the in-training evaluation episodes, over seeds:\n\n"
        f"{curves}\n\nFinal policies, every seed: IQM over the seeds with 95 % bootstrap intervals\n\n{seeds}\n\n"
        f"Seed 0's final policies in detail:\n"
    )
    table = _report(out, results, args, extra)
    print(curves, seeds, table, sep="\n\n")
    print(f"\nreport: {out / 'report.md'}")


def _success(tiers: dict[str, dict], controller: str) -> dict[str, dict[str, float]]:
    """tier -> scenario -> the controller's success rate."""
    return {t: {sc: r[controller]["success_rate"] for sc, r in results.items()} for t, results in tiers.items()}


def final_table(baselines: dict[str, dict[str, float]], groups: dict[str, dict[str, list[float]]]) -> str:
    """Markdown, a row per scenario: each baseline's success rate (``baselines``: controller ->
    scenario -> rate), each group's IQM over its seeds with the 95 % bootstrap interval (``groups``:
    name -> scenario -> a rate per seed), and the first group minus the second with its interval,
    marked where it excludes 0."""
    from .statistics import iqm_difference, iqm_estimate

    if len(groups) != 2:
        raise ValueError(f"final_table compares two groups of policies, got {len(groups)}: {list(groups)}")
    (name_a, a), (name_b, b) = groups.items()
    if set(a) != set(b) or any(set(v) != set(a) for v in baselines.values()):
        raise ValueError("final_table needs the same scenarios for every row")
    n = len(next(iter(a.values())))
    head = ["scenario", *baselines, f"{name_a}: IQM (n = {n})", f"{name_b}: IQM", f"{name_a} - {name_b}"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for j, sc in enumerate(a):
        d = iqm_difference(a[sc], b[sc], seed=j)
        cells = [f"{baselines[c][sc]:.2f}" for c in baselines]
        cells += [
            _ci(iqm_estimate(a[sc], j)),
            _ci(iqm_estimate(b[sc], j)),
            _ci(d) + (" (significant)" if d.significant else ""),
        ]
        rows.append(f"| {sc} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def parse(argv: list[str] | None = None, prog: str | None = None) -> argparse.Namespace:
    from agents.imitation import DaggerConfig
    from agents.ppo import PPOConfig
    from agents.residual import ResidualConfig
    from mine_nav_common.options import add_config_arguments, config_from_arguments

    paragraphs = __doc__.split("\n\n")
    ap = ArgumentParser(prog=prog, description=paragraphs[0], epilog=paragraphs[3])
    ap.add_argument("mode", nargs="?", default="train", choices=["train", "compare", "sweep"])
    ap.add_argument(
        "--config",
        type=Path,
        help="YAML of config fields per concern ({ppo: {...}, dagger: {...}}), e.g. a sweep's best.yaml",
    )
    ap.add_argument("--observation", default="scan", choices=["edges", "scan"])
    ap.add_argument(
        "--scenarios",
        help=f"training scenario family, file, or comma-separated list (default: mixed; {SCRATCH_SCENARIOS} for "
        "--policy scratch)",
    )
    ap.add_argument("--timesteps", type=int, help=f"env steps of each run (default, by --policy: {DEFAULT_TIMESTEPS})")
    ap.add_argument(
        "--n-envs", type=int, help=f"training envs (default: {SCRATCH_N_ENVS} for --policy scratch, else 4)"
    )
    ap.add_argument(
        "--vec-env",
        choices=["native", "subprocess", "in_process"],
        help="how the training envs are stepped: native (MineNavVectorEnv: the loaders in --workers processes; "
        "the default for --policy scratch), subprocess (SB3's SubprocVecEnv, a process per env; the default with "
        "DAgger or the residual, as the shipped models were trained) or in_process (SB3's DummyVecEnv)",
    )
    ap.add_argument("--workers", type=int, default=1, help="native: processes the loaders are split over")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", default="0,1,2", help="compare mode: seeds per observation")
    ap.add_argument("--out", default="runs", help="the folder the runs are written in")
    ap.add_argument("--name", help="run name (default: <observation>-s<seed>)")
    ap.add_argument(
        "--resume",
        type=Path,
        help="go on with an interrupted run to --timesteps in all: its directory (its newest checkpoint), a "
        "checkpoint (RUN/checkpoints/ppo_N_steps.zip) or a policy directory; the run's directory is then the output",
    )
    ap.add_argument(
        "--eval-freq",
        type=int,
        help=f"evaluate every this many steps (default: {SCRATCH_EVAL[0]} for --policy scratch, or a quarter of "
        "--timesteps when that is less; else 50000)",
    )
    ap.add_argument(
        "--checkpoint-freq", type=int, default=50_000, help="save a checkpoint (RUN/checkpoints/) every this many steps"
    )
    ap.add_argument(
        "--report-tiers",
        type=lambda text: [t for t in text.split(",") if t],
        default=["families", "validation"],
        help="the tiers of the final report, comma-separated: families (held-out seeds 4000+ of every family), "
        "validation (scenarios/*.yaml), test (scenarios/test/*.yaml); the PID and the oracle beside the policy",
    )
    ap.add_argument("--report-episodes", type=int, default=10, help="episodes per family and per file in the report")
    ap.add_argument("--report-families", help="tier 1's families, comma-separated (default: every family)")
    ap.add_argument("--eval-workers", type=int, default=default_workers(), help="processes of the report's episodes")
    ap.add_argument(
        "--eval-episodes",
        type=int,
        help=f"episodes of each evaluation, in training and after (default: {SCRATCH_EVAL[1]} for --policy "
        "scratch, else 10)",
    )
    ap.add_argument(
        "--policy",
        choices=["scratch", "dagger", "residual"],
        default="scratch",
        help="scratch: plain PPO from a random start; dagger: PPO fine-tunes a DAgger clone of the PID "
        "follower; residual (edges only): PPO fine-tunes a correction to the PID's action, first fitted by "
        "DAgger to the oracle's (compare: scratch or dagger)",
    )
    ap.add_argument("--no-progress", action="store_true")
    ray = ap.add_argument_group('Ray Tune (compare, sweep; needs pip install ".[ray]")')
    ray.add_argument("--ray", action="store_true", help="run each (observation, seed) as a Ray Tune trial")
    ray.add_argument(
        "--address", help="a Ray cluster to join: auto, HOST:PORT or ray://HOST:PORT (default: a local Ray)"
    )
    ray.add_argument("--cpus-per-trial", type=float, default=1.0, help="CPUs Ray reserves for each trial")
    ray.add_argument("--resume-sweep", type=Path, help="continue the interrupted Ray experiment in this directory")
    ray.add_argument(
        "--space", type=Path, help="sweep: the search-space YAML ({ppo: {learning_rate: {loguniform: [1e-5, 1e-3]}}})"
    )
    ray.add_argument("--trials", type=int, default=8, help="sweep: how many configurations to try")
    configs = {"ppo": PPOConfig, "dagger": DaggerConfig, "residual": ResidualConfig}
    for prefix, cls in configs.items():
        add_config_arguments(ap, cls, prefix)
    args = ap.parse_args(argv)
    if args.mode == "compare" and args.policy == "residual":
        ap.error("compare trains both observations: --policy scratch (default) or dagger; the residual reads edges")
    scratch = args.policy == "scratch"
    if args.timesteps is None:
        args.timesteps = DEFAULT_TIMESTEPS[args.policy]
    if args.n_envs is None:
        args.n_envs = SCRATCH_N_ENVS if scratch else 4
    if args.scenarios is None:
        args.scenarios = SCRATCH_SCENARIOS if scratch else "mixed"
    if args.eval_freq is None:
        args.eval_freq = min(SCRATCH_EVAL[0], max(args.timesteps // 4, 1)) if scratch else 50_000
    if args.eval_episodes is None:
        args.eval_episodes = SCRATCH_EVAL[1] if scratch else 10
    from agents.evaluate import TIERS

    bad_tiers = [t for t in args.report_tiers if t not in TIERS]
    if bad_tiers:
        ap.error(f"--report-tiers: unknown tier(s) {bad_tiers}; valid: {list(TIERS)}")
    if args.report_episodes < 1 or args.eval_workers < 1:
        ap.error("--report-episodes and --eval-workers must be >= 1")
    if args.timesteps < 1 or args.n_envs < 1 or args.checkpoint_freq < 1 or not 1 <= args.workers <= args.n_envs:
        ap.error("--timesteps, --n-envs and --checkpoint-freq must be >= 1, --workers in [1, --n-envs]")
    from_file = _config_file(args.config, list(configs), ap) if args.config else {}
    for prefix, cls in configs.items():
        defaults = from_file.get(prefix)
        if scratch and prefix == "ppo":  # plain PPO's own defaults under the file's and the command line's
            defaults = _scratch_ppo_defaults(args, defaults or {})
        try:
            setattr(args, prefix, config_from_arguments(args, cls, prefix, defaults))
        except (TypeError, ValueError) as exc:
            ap.error(f"{args.config}: {exc}" if prefix in from_file else str(exc))
    if scratch:
        args.ppo = dataclasses.replace(args.ppo, env_kwargs=merge_options(SCRATCH_ENV, args.ppo.env_kwargs))
        if args.mode == "train" and args.observation == "edges" and args.ppo.mirror_straight.value == "open_side":
            if "ppo__mirror_straight" in vars(args) or "mirror_straight" in from_file.get("ppo", {}):
                ap.error("--ppo-mirror-straight open_side compares the scan's halves: it needs --observation scan")
    if args.mode == "sweep" and not (args.space or args.resume_sweep):
        ap.error("sweep needs --space FILE.yaml (or --resume-sweep DIR)")
    if args.ray or args.address or args.resume_sweep or args.mode == "sweep":
        from .experiments import ExperimentError, require_ray

        if args.mode == "train":
            ap.error("--ray, --address and --resume-sweep apply to compare and sweep")
        args.ray = True
        try:
            require_ray()
        except ExperimentError as exc:
            ap.error(str(exc))
    if args.mode == "sweep" and args.space:
        from .experiments import load_space

        try:  # the whole file is checked before any trial starts
            load_space(args.space, {"ppo": args.ppo, "dagger": args.dagger, "residual": args.residual})
        except ExperimentError as exc:
            ap.error(str(exc))
    if args.trials < 1:
        ap.error("--trials must be >= 1")
    if args.cpus_per_trial <= 0:
        ap.error("--cpus-per-trial must be > 0")
    if args.mode == "train" and args.policy == "residual" and args.observation != "edges":
        ap.error("--policy residual needs --observation edges (the PID follower reads the edge features)")
    return args


def _config_file(path: Path, concerns: list[str], ap: argparse.ArgumentParser) -> dict:
    import yaml

    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        ap.error(f"--config {path}: {exc}")
    if (
        not isinstance(data, dict)
        or not set(data) <= set(concerns)
        or not all(isinstance(v, dict) for v in data.values())
    ):
        ap.error(f"--config {path}: must map concerns {concerns} to their fields")
    return data


def sweep(args: argparse.Namespace) -> None:
    from .experiments import sweep as sweep_on_ray

    sweep_on_ray(args, Path(args.out) / (args.name or "sweep"), train_kwargs)


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    args = parse(argv, prog)
    try:
        {"compare": compare, "sweep": sweep, "train": main_job}[args.mode](args)
    except KeyboardInterrupt:
        sys.exit(130)
    except RuntimeError as exc:
        from .experiments import ExperimentError

        if not isinstance(exc, ExperimentError):
            raise
        sys.exit(f"error: {exc}")


if __name__ == "__main__":
    main()
