"""Training runs as Ray Tune trials: the same results as sequentially, and a killed trial resumes."""

import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("ray.tune", reason='the Ray path needs the ray extra: pip install ".[ray]"')

from agents.ppo import train
from mine_nav_env import ENV_ID
from mine_nav_tools.experiments import ExperimentError, connect, load_space, run_trials
from mine_nav_tools.training import parse, train_kwargs

TINY = [
    "compare", "--policy", "dagger", "--seeds", "0", "--timesteps", "512", "--eval-freq", "256", "--n-envs", "1",
    "--dagger-iterations", "1", "--dagger-steps-per-iteration", "256", "--dagger-critic-warmup-steps", "0",
    "--ppo-n-steps", "128", "--ppo-batch-size", "64", "--eval-episodes", "1", "--no-progress",
]  # fmt: skip


@pytest.fixture(scope="module")
def local_ray():
    import ray

    connect(None, num_cpus=2)
    yield
    ray.shutdown()


@pytest.mark.slow
def test_a_trial_through_ray_gives_the_sequential_curve(local_ray, tmp_path: Path) -> None:
    args = parse([*TINY, "--ray"])
    spec = {"observation": "edges", "seed": 0, "policy": "dagger", "dir": "edges-s0"}
    run_trials(args, {"trial": spec}, tmp_path / "ray", train_kwargs, name="same")
    sequential = train(**train_kwargs(args, "edges", 0, tmp_path / "seq", "dagger") | {"progress_bar": False})
    through_ray = json.loads((tmp_path / "ray" / "edges-s0" / "eval_curve.json").read_text())
    assert through_ray == json.loads((sequential.parent / "eval_curve.json").read_text())
    assert [p["steps"] for p in through_ray] == [0, 256, 512]
    meta = json.loads((tmp_path / "ray" / "edges-s0" / "final" / "meta.json").read_text())
    assert meta["steps"] == 512 and meta["env_id"] == ENV_ID


@pytest.mark.slow
def test_a_killed_trial_resumes_from_its_checkpoint_and_ends_at_the_same_step_count(local_ray, tmp_path: Path) -> None:
    # long enough for the kill to land mid-run on a fast machine (the first checkpoint is at 256 steps)
    args = parse([*TINY, "--ray", "--timesteps", "2560"])
    spec = {"observation": "edges", "seed": 0, "policy": "dagger", "dir": "edges-s0"}
    outcome: dict = {}
    runner = threading.Thread(
        target=lambda: outcome.update(r=run_trials(args, {"trial": spec}, tmp_path, train_kwargs, name="kill"))
    )
    runner.start()
    deadline = time.time() + 300
    trial_dirs: list[Path] = []
    while time.time() < deadline and not trial_dirs:
        # Tune persists the checkpoint and the trial's files (worker.pid) to storage one after the other
        trial_dirs = [
            p.parent
            for p in (tmp_path / "ray" / "kill").glob("*/checkpoint_000000")
            if (p.parent / "worker.pid").exists()
        ]
        time.sleep(0.2)
    assert trial_dirs, "no checkpoint within 5 min"
    killed = int((trial_dirs[0] / "worker.pid").read_text())
    os.kill(killed, signal.SIGKILL)
    runner.join(timeout=600)
    assert not runner.is_alive()
    (result,) = outcome["r"]
    assert int((trial_dirs[0] / "worker.pid").read_text()) != killed, "a new worker took the trial over"
    assert result.metrics["steps"] == 2560
    curve = json.loads((tmp_path / "edges-s0" / "eval_curve.json").read_text())
    assert [p["steps"] for p in curve] == list(range(0, 2561, 256))


def test_an_unreachable_address_fails_fast() -> None:
    t0 = time.time()
    with pytest.raises(ExperimentError, match="no Ray cluster answers there"):
        connect("127.0.0.1:9")
    assert time.time() - t0 < 10


def test_ray_flags_outside_compare_are_refused(capsys) -> None:
    with pytest.raises(SystemExit):
        parse(["--ray"])
    assert "apply to compare" in capsys.readouterr().err


@pytest.mark.slow
def test_a_sweep_writes_its_table_plot_and_a_best_config_that_train_accepts(local_ray, tmp_path: Path) -> None:
    space = tmp_path / "space.yaml"
    space.write_text("ppo:\n  learning_rate: {loguniform: [1.0e-4, 1.0e-3]}\n  n_epochs: {choice: [2, 3]}\n")
    args = parse(
        ["sweep", *TINY[1:], "--space", str(space), "--trials", "2", "--out", str(tmp_path), "--policy", "scratch"]
    )
    from mine_nav_tools.experiments import sweep

    made = sweep(args, tmp_path / "sweep", train_kwargs)
    table = made["results"].read_text()
    assert table.count("\n| ") == 3 and "ppo.learning_rate" in table  # the header and two trials
    assert (tmp_path / "sweep" / "trials.png").stat().st_size > 5000
    best = parse(["--config", str(made["best"])])
    assert 1e-4 <= best.ppo.learning_rate <= 1e-3 and best.ppo.n_epochs in (2, 3)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "ppo:\n  learning_rat: {uniform: [0.1, 0.2]}\n",
            r"ppo\.learning_rat: not a field of PPOConfig; valid: \['batch_size'",
        ),
        (
            "optimiser:\n  lr: {uniform: [0.1, 0.2]}\n",
            r"optimiser: not a concern; valid: \['dagger', 'ppo', 'residual'\]",
        ),
        ("ppo:\n  gamma: {uniform: [0.99, 0.98]}\n", r"ppo\.gamma: uniform range \[0\.99, 0\.98\] is empty"),
        ("ppo:\n  n_epochs: {uniform: [1, 5]}\n", r"ppo\.n_epochs: is int: use randint"),
        ("ppo:\n  gamma: {randint: [0, 1]}\n", r"ppo\.gamma: is float: use uniform or loguniform"),
        ("ppo:\n  gamma: {normal: [0, 1]}\n", r"ppo\.gamma: must be one of \{kind: values\}"),
        ("ppo:\n  learning_rate: {loguniform: [0, 1]}\n", r"loguniform needs lo > 0"),
        ("ppo:\n  gamma: {choice: []}\n", r"choice needs a non-empty list"),
        ("ppo:\n  gamma: {uniform: [0.9, '1']}\n", r"uniform needs \[lo, hi\] of numbers"),
        ("ppo:\n  gamma: {choice: [0.9, 1.5]}\n", r"ppo\.gamma: value 1\.5 is refused"),
        ("[1, 2]\n", r"must map concerns"),
    ],
)
def test_a_bad_search_space_is_refused_naming_the_file_and_the_field(tmp_path: Path, text: str, message: str) -> None:
    space = tmp_path / "space.yaml"
    space.write_text(text)
    args = parse([])
    with pytest.raises(ExperimentError, match=message) as err:
        load_space(space, {"ppo": args.ppo, "dagger": args.dagger, "residual": args.residual})
    assert str(space) in str(err.value)


def test_the_sweep_command_checks_its_space_before_starting(tmp_path: Path, capsys) -> None:
    space = tmp_path / "space.yaml"
    space.write_text("ppo:\n  gamma: {uniform: [0.99, 0.98]}\n")
    with pytest.raises(SystemExit):
        parse(["sweep", "--space", str(space)])
    assert "is empty" in capsys.readouterr().err


def test_the_shipped_search_space_is_valid() -> None:
    args = parse([])
    space = load_space(Path(__file__).parents[1] / "hyperparams" / "space_ppo.yaml", {"ppo": args.ppo})
    assert set(space["ppo"]) == {"learning_rate", "n_epochs", "gamma", "ent_coef"}


@pytest.mark.slow
def test_an_interrupted_comparison_resumes_with_resume_sweep(tmp_path: Path) -> None:
    """Ctrl-C on the driver after a first checkpoint; ``--resume-sweep`` then finishes every trial
    from where it stood, and the report is written."""
    import subprocess
    import sys

    root = Path(__file__).parents[1]
    command = [sys.executable, "train.py", *TINY, "--ray", "--timesteps", "768", "--report-tiers", "families", "--report-families", "straight",
               "--out", str(tmp_path)]  # fmt: skip
    driver = subprocess.Popen(command, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    experiment = tmp_path / "compare" / "ray" / "compare"
    deadline = time.time() + 300
    while time.time() < deadline and not list(experiment.glob("*/checkpoint_000000")):
        time.sleep(0.2)
    assert list(experiment.glob("*/checkpoint_000000")), "no checkpoint within 5 min"
    driver.send_signal(signal.SIGINT)
    driver.wait(timeout=120)
    assert not (tmp_path / "compare" / "report.md").exists(), "interrupted before the end"
    resumed = subprocess.run(
        [*command, "--resume-sweep", str(experiment)], cwd=root, capture_output=True, text=True, timeout=600
    )
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    for run in ("edges-s0", "scan-s0"):
        curve = json.loads((tmp_path / "compare" / run / "eval_curve.json").read_text())
        assert [p["steps"] for p in curve] == [0, 256, 512, 768]
    report = (tmp_path / "compare" / "report.md").read_text()
    assert "| edges: IQM (n = 1) |" in report and "| edges - scan |" in report  # the final policies' table
