"""The rl-zoo3 route: the shipped hyperparameters are train.py --policy scratch's, and train MineNav
with rl-zoo3's own command."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from mine_nav_tools.training import parse, train_kwargs

ROOT = Path(__file__).parents[1]


def test_shipped_hyperparameters_are_the_scratch_settings(tmp_path: Path) -> None:
    (hp,) = yaml.load((ROOT / "hyperparams" / "ppo.yml").read_text(), Loader=yaml.SafeLoader).values()
    # what train.py --policy scratch --observation scan would train with
    run = train_kwargs(parse(["--policy", "scratch", "--observation", "scan"]), "scan", 0, tmp_path, "scratch")
    cfg = run["config"]
    assert hp["n_envs"] == run["n_envs"]
    assert (hp["n_steps"], hp["batch_size"], hp["n_epochs"]) == (cfg.n_steps, cfg.batch_size, cfg.n_epochs)
    schedule, rate = hp["learning_rate"].split("_")
    assert (schedule, float(rate)) == ("lin", cfg.learning_rate) and cfg.lr_schedule == "linear"
    assert (hp["use_sde"], hp["sde_sample_freq"]) == (cfg.use_sde, cfg.sde_sample_freq)
    assert f"log_std_init={cfg.log_std_init}" in hp["policy_kwargs"]
    (only,) = hp["env_wrapper"]
    ((wrapper, mirror),) = only.items()
    assert wrapper == "agents.symmetry.CommandMirror"
    assert mirror == {"mirrored": cfg.mirror_turn, "straight": cfg.mirror_straight}
    env = dict(hp["env_kwargs"])
    assert env.pop("scenario") == run["scenario"] and env.pop("observation") == "scan"
    assert env == cfg.training_env_kwargs()


@pytest.mark.slow
def test_rl_zoo3_trains_with_the_shipped_hyperparameters(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3", reason='the rl-zoo3 route needs the zoo extra: pip install ".[zoo]"')
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "MineNav-v5", "--gym-packages", "mine_nav_env",
        "-conf", str(ROOT / "hyperparams" / "ppo.yml"), "-n", "4096", "--eval-freq", "-1", "--log-folder", str(tmp_path),
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "total_timesteps | 4096" in done.stdout  # one rollout: 256 steps x 16 envs
    (run,) = (tmp_path / "ppo").glob("MineNav-v5_*")
    assert (run / "MineNav-v5.zip").is_file() and (run / "MineNav-v5" / "vecnormalize.pkl").is_file()
