"""Training runs as Ray Tune trials: ``train.py compare --ray`` and ``train.py sweep``.

Each trial runs the project's own training function (``agents.ppo.train``) in a Ray worker. After
every evaluation it reports the success rate and return to Tune with a checkpoint (the policy as
it stands, with its learning curve), so a trial whose worker dies resumes from its last
checkpoint (``FailureConfig(max_failures=...)``) and an interrupted experiment resumes with
``Tuner.restore``. The driver rebuilds each trial's run directory from its last checkpoint, so
the report, the curves and ``results.json`` are those of the sequential path, wherever the
trials ran. Needs the ``ray`` extra: ``pip install ".[ray]"``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import socket
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

INSTALL_HINT = 'the Ray path needs the ray extra: pip install ".[ray]" (ray[tune] and optuna)'
CONNECT_TIMEOUT = 5.0  # s: an address that does not answer in this long is refused


class ExperimentError(RuntimeError):
    """A Ray experiment cannot start: Ray missing, a cluster not reachable, a bad search space."""


def require_ray() -> Any:
    """``ray.tune``, or an ``ExperimentError`` saying how to install it."""
    try:
        from ray import tune
    except ImportError:
        raise ExperimentError(INSTALL_HINT) from None
    return tune


def connect(address: str | None, num_cpus: int | None = None) -> None:
    """Start a local Ray instance (``address`` None) with the machine's CPUs, or join a cluster
    (``auto``, ``HOST:PORT`` or ``ray://HOST:PORT``); an address that does not answer within
    ``CONNECT_TIMEOUT`` raises ``ExperimentError`` instead of hanging."""
    require_ray()
    import ray

    if address not in (None, "auto"):
        host, _, port = address.removeprefix("ray://").rpartition(":")
        try:
            with socket.create_connection((host or "127.0.0.1", int(port)), timeout=CONNECT_TIMEOUT):
                pass
        except (OSError, ValueError) as exc:
            raise ExperimentError(f"--address {address}: no Ray cluster answers there ({exc})") from None
    if ray.is_initialized():
        return
    try:
        ray.init(address=address, num_cpus=num_cpus if address is None else None, include_dashboard=False,
                 log_to_driver=False, configure_logging=False)  # fmt: skip
    except ConnectionError as exc:
        raise ExperimentError(f"--address {address}: {exc}") from None


def _namespace(args: argparse.Namespace) -> dict[str, Any]:
    """The training arguments a trial needs, as plain picklable values."""
    return {k: v for k, v in vars(args).items() if k not in ("mode", "ray", "address", "cpus_per_trial", "func")}


def _run(config: dict[str, Any], make_kwargs: Callable[..., dict[str, Any]]) -> None:
    """One trial: train ``config['observation']`` with ``config['seed']`` (and the sweep's
    overrides), reporting after each evaluation; resumes from Tune's checkpoint after a failure.
    ``make_kwargs(args, observation, seed, out, policy)``: ``agents.ppo.train``'s arguments for a
    run (the command line's ``training.train_kwargs``, handed in, so this module imports no command)."""
    from ray import tune

    from agents.ppo import train

    args = argparse.Namespace(**config["args"])
    for concern, fields in config.get("overrides", {}).items():  # a sweep's sampled values
        setattr(args, concern, dataclasses.replace(getattr(args, concern), **fields))
    work = Path(tune.get_context().get_trial_dir()) / "run"
    (work.parent / "worker.pid").write_text(str(os.getpid()))
    resume, done = None, 0
    checkpoint = tune.get_checkpoint()
    if checkpoint is not None:
        resume = work / "restored"
        shutil.rmtree(resume, ignore_errors=True)
        with checkpoint.as_directory() as directory:
            shutil.copytree(directory, resume)
        done = int(json.loads((resume / "meta.json").read_text())["steps"])

    def send(directory: Path, steps: int, point: dict[str, float]) -> None:
        metrics = {"steps": steps, "success_rate": point["success_rate"], "mean_return": point["mean_return"]}
        tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(directory))

    def report(curve: list[dict[str, float]], save: Any) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            save(Path(tmp))
            send(Path(tmp), curve[-1]["steps"], curve[-1])

    kwargs = make_kwargs(args, config["observation"], config["seed"], work, config["policy"])
    kwargs.update(resume=resume, total_timesteps=args.timesteps, on_evaluation=report, progress_bar=False)
    if done < args.timesteps:
        final = train(**kwargs)
        with tempfile.TemporaryDirectory() as tmp:  # the end of training, when it is no evaluation point
            shutil.copytree(final, tmp, dirs_exist_ok=True)
            shutil.copy(work / "eval_curve.json", Path(tmp) / "eval_curve.json")
            curve = json.loads((work / "eval_curve.json").read_text())
            last = curve[-1] if curve else {"success_rate": 0.0, "mean_return": 0.0}
            send(Path(tmp), json.loads((final / "meta.json").read_text())["steps"], last)


def run_trials(
    args: argparse.Namespace,
    space: dict[str, Any],
    out: Path,
    make_kwargs: Callable[..., dict[str, Any]],
    *,
    name: str,
    tune_config: Any = None,
    max_failures: int = 2,
) -> list[Any]:
    """Run the trials of ``space`` (its ``trial``: a spec with ``observation``, ``seed``, ``policy``
    and a ``dir`` name, or a grid of them; ``overrides``: config fields per concern) through Tune,
    or continue the experiment in ``args.resume_sweep``, and lay each trial's last checkpoint out
    as ``out/<dir>/`` (``final/`` and ``eval_curve.json``); returns Tune's results."""
    tune = require_ray()
    connect(args.address, None)
    trainable = tune.with_resources(tune.with_parameters(trial, make_kwargs=make_kwargs), {"cpu": args.cpus_per_trial})
    if args.resume_sweep is not None:
        if not tune.Tuner.can_restore(str(args.resume_sweep)):
            raise ExperimentError(f"--resume-sweep {args.resume_sweep}: no Ray experiment to resume there")
        tuner = tune.Tuner.restore(str(args.resume_sweep), trainable=trainable, resume_errored=True)
    else:
        tuner = tune.Tuner(
            trainable,
            param_space={"args": _namespace(args), **space},
            tune_config=tune_config,
            run_config=tune.RunConfig(
                name=name,
                storage_path=str((out / "ray").resolve()),
                failure_config=tune.FailureConfig(max_failures=max_failures),
                checkpoint_config=tune.CheckpointConfig(num_to_keep=2),
                verbose=1,
            ),
        )
    results = tuner.fit()
    for result in results:
        if result.error is not None:
            raise ExperimentError(f"a trial failed: {result.error}")
    # Ctrl-C stops Tune gracefully: fit returns, with trials short of their steps
    unfinished = sum((r.metrics or {}).get("steps", 0) < args.timesteps for r in results)
    if unfinished:
        where = args.resume_sweep or (out / "ray" / name)
        raise ExperimentError(
            f"stopped with {unfinished} of {len(results)} trials unfinished; continue with --resume-sweep {where}"
        )
    for result in results:
        run = out / _dir(result.config)
        with result.checkpoint.as_directory() as directory:
            shutil.rmtree(run / "final", ignore_errors=True)
            shutil.copytree(directory, run / "final")
            shutil.copy(Path(directory) / "eval_curve.json", run / "eval_curve.json")
    return list(results)


def _dir(config: dict[str, Any]) -> str:
    """A trial's run directory: its spec's ``dir``, or (sweeps) the sampled values."""
    overrides = config.get("overrides") or {}
    values = "_".join(
        f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for c in overrides.values() for k, v in c.items()
    )
    return config["trial"]["dir"] + (f"-{values}" if values else "")


def trial(config: dict[str, Any], make_kwargs: Callable[..., dict[str, Any]]) -> None:
    """A Tune trial (Tune names the trials after it): a grid point's ``trial`` spec, the shared
    ``args`` and a sweep's ``overrides``."""
    _run({**config["trial"], "args": config["args"], "overrides": config.get("overrides", {})}, make_kwargs)


def compare(
    args: argparse.Namespace,
    out: Path,
    seeds: list[int],
    make_kwargs: Callable[..., dict[str, Any]],
    observations: tuple[str, ...] = ("edges", "scan"),
) -> dict[str, list[Path]]:
    """The comparison's trials (each observation and seed) through Ray; the same run directories as sequentially."""
    tune = require_ray()
    trials = [
        {"observation": o, "seed": s, "policy": args.policy, "dir": f"{o}-s{s}"} for o in observations for s in seeds
    ]
    t0 = time.time()
    run_trials(args, {"trial": tune.grid_search(trials)}, out, make_kwargs, name="compare")
    print(f"{len(trials)} trials through Ray in {(time.time() - t0) / 60:.1f} min")
    return {o: [out / f"{o}-s{s}" / "final" for s in seeds] for o in observations}


SEARCH_KINDS = ("uniform", "loguniform", "randint", "choice")
"""How a search-space file draws a field: ``uniform: [lo, hi]``, ``loguniform: [lo, hi]``,
``randint: [lo, hi]`` (both ends included) or ``choice: [a, b, ...]``."""


def load_space(path: Path, configs: dict[str, Any]) -> dict[str, dict[str, tuple[str, list[Any]]]]:
    """Read and check a search-space file: ``{CONCERN: {FIELD: {KIND: VALUES}}}`` for the
    concerns of ``configs`` (e.g. ``ppo``: ``PPOConfig``). Raises ``ExperimentError`` naming the
    file and the field for an unknown concern, field or kind, wrong types, an empty range or a
    value the config refuses; nothing is run before the whole file is good."""
    import typing

    import yaml

    def fail(where: str, what: str) -> ExperimentError:
        return ExperimentError(f"{path}: {where}: {what}")

    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise ExperimentError(f"{path}: cannot read the search space ({exc})") from None
    except yaml.YAMLError as exc:
        raise ExperimentError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(data, dict) or not data:
        raise ExperimentError(f"{path}: must map concerns {sorted(configs)} to fields to search")
    space: dict[str, dict[str, tuple[str, list[Any]]]] = {}
    for concern, fields in data.items():
        if concern not in configs:
            raise fail(str(concern), f"not a concern; valid: {sorted(configs)}")
        cls = type(configs[concern])
        names = {f.name for f in dataclasses.fields(cls)}
        hints = typing.get_type_hints(cls)
        if not isinstance(fields, dict) or not fields:
            raise fail(concern, "must map field names to {kind: values}")
        for name, spec in fields.items():
            where = f"{concern}.{name}"
            if name not in names:
                raise fail(where, f"not a field of {cls.__name__}; valid: {sorted(names)}")
            if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in SEARCH_KINDS:
                raise fail(where, f"must be one of {{kind: values}} with kind in {list(SEARCH_KINDS)}, got {spec!r}")
            kind, values = next(iter(spec.items()))
            if not isinstance(values, list) or not values:
                raise fail(where, f"{kind} needs a non-empty list of values, got {values!r}")
            if kind != "choice":
                numeric = int if kind == "randint" else (int, float)
                if len(values) != 2 or not all(isinstance(v, numeric) and not isinstance(v, bool) for v in values):
                    raise fail(
                        where,
                        f"{kind} needs [lo, hi] of {'integers' if kind == 'randint' else 'numbers'}, got {values!r}",
                    )
                if not values[0] < values[1]:
                    raise fail(where, f"{kind} range [{values[0]}, {values[1]}] is empty (needs lo < hi)")
                if kind == "loguniform" and values[0] <= 0:
                    raise fail(where, f"loguniform needs lo > 0, got {values[0]}")
                if (hints[name] is int) != (kind == "randint"):
                    raise fail(
                        where,
                        f"is {getattr(hints[name], '__name__', hints[name])}: use {'randint' if hints[name] is int else 'uniform or loguniform'}",
                    )
            for value in values:
                try:
                    dataclasses.replace(configs[concern], **{name: value})
                except (TypeError, ValueError) as exc:
                    raise fail(where, f"value {value!r} is refused: {exc}") from None
            space.setdefault(concern, {})[name] = (kind, values)
    return space


def tune_space(space: dict[str, dict[str, tuple[str, list[Any]]]]) -> dict[str, dict[str, Any]]:
    """The search space as Tune distributions."""
    tune = require_ray()
    make = {
        "uniform": lambda v: tune.uniform(*v),
        "loguniform": lambda v: tune.loguniform(*v),
        "randint": lambda v: tune.randint(v[0], v[1] + 1),
        "choice": tune.choice,
    }
    return {c: {f: make[kind](values) for f, (kind, values) in fields.items()} for c, fields in space.items()}


def sweep(args: argparse.Namespace, out: Path, make_kwargs: Callable[..., dict[str, Any]]) -> dict[str, Any]:
    """A hyperparameter search over ``args.space``: Optuna samples, ASHA stops the trials whose
    evaluation success rate falls behind; writes ``results.md``, ``trials.png`` and ``best.yaml``
    (the best trial's configs, for ``train.py --config``)."""
    import yaml

    tune = require_ray()
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.optuna import OptunaSearch

    configs = {"ppo": args.ppo, "dagger": args.dagger, "residual": args.residual}
    space = load_space(args.space, configs)
    evaluations = max(1, args.timesteps // args.eval_freq)
    spec = {"observation": args.observation, "seed": args.seed, "policy": args.policy, "dir": "trial"}
    tune_config = tune.TuneConfig(
        search_alg=OptunaSearch(seed=args.seed),
        scheduler=ASHAScheduler(max_t=evaluations + 2, grace_period=1, reduction_factor=2),
        metric="success_rate",
        mode="max",
        num_samples=args.trials,
    )
    t0 = time.time()
    results = run_trials(
        args, {"trial": spec, "overrides": tune_space(space)}, out, make_kwargs, name="sweep", tune_config=tune_config
    )
    minutes = (time.time() - t0) / 60
    rows = sorted(
        (
            (r.metrics.get("success_rate", 0.0), r.metrics.get("mean_return", 0.0), r.metrics.get("steps", 0), r)
            for r in results
        ),
        key=lambda row: (-row[0], -row[1]),
    )
    fields = [(c, f) for c, fs in space.items() for f in fs]
    lines = [
        f"# sweep: {len(results)} trials, {minutes:.1f} min\n",
        "| " + " | ".join([f"{c}.{f}" for c, f in fields] + ["success", "return", "steps"]) + " |",
        "|" + "---|" * (len(fields) + 3),
    ]
    for success, ret, steps, r in rows:
        values = [r.config["overrides"][c][f] for c, f in fields]
        cells = [f"{v:.4g}" if isinstance(v, float) else str(v) for v in values]
        lines.append("| " + " | ".join([*cells, f"{100 * success:.0f} %", f"{ret:.1f}", str(steps)]) + " |")
    (out / "results.md").write_text("\n".join(lines) + "\n")
    best = rows[0][3].config["overrides"]
    chosen = {c: dataclasses.asdict(dataclasses.replace(configs[c], **best.get(c, {}))) for c in space}
    chosen = json.loads(json.dumps(chosen))  # plain YAML: enum fields by their values, tuples as lists
    (out / "best.yaml").write_text(
        f"# the best of {len(results)} trials ({100 * rows[0][0]:.0f} % success); python train.py --config {out / 'best.yaml'}\n"
        + yaml.safe_dump(chosen, sort_keys=False)
    )
    _plot_trials(results, out / "trials.png")
    print("\n".join(lines))
    print(f"\nbest: {out / 'best.yaml'}")
    return {"results": out / "results.md", "best": out / "best.yaml"}


def _plot_trials(results: list[Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for r in results:
        df = r.metrics_dataframe
        if df is not None and len(df):
            ax.plot(df["steps"], df["success_rate"], marker="o", alpha=0.7)
    ax.set_xlabel("PPO steps")
    ax.set_ylabel("evaluation success rate")
    ax.set_title(f"{len(results)} trials (ASHA stops the laggards)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
