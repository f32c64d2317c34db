"""The rl-zoo3 route: the shipped hyperparameters are train.py --policy scratch's, and train MineNav
with rl-zoo3's own command."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from mine_nav_common.options import merge_options
from mine_nav_tools.training import SCRATCH_ENV, SCRATCH_N_ENVS, SCRATCH_PPO, SCRATCH_SCAN_ENV, SCRATCH_SCENARIOS

ROOT = Path(__file__).parents[1]


def test_shipped_hyperparameters_are_the_scratch_settings() -> None:
    (hp,) = yaml.load((ROOT / "hyperparams" / "ppo.yml").read_text(), Loader=yaml.SafeLoader).values()
    assert hp["n_envs"] == SCRATCH_N_ENVS
    assert (hp["n_steps"], hp["batch_size"]) == (SCRATCH_PPO["n_steps"], SCRATCH_PPO["batch_size"])
    schedule, rate = hp["learning_rate"].split("_")
    assert (schedule, float(rate)) == ("lin", SCRATCH_PPO["learning_rate"]) and SCRATCH_PPO["lr_schedule"] == "linear"
    assert (hp["use_sde"], hp["sde_sample_freq"]) == (SCRATCH_PPO["use_sde"], SCRATCH_PPO["sde_sample_freq"])
    assert f"log_std_init={SCRATCH_PPO['log_std_init']}" in hp["policy_kwargs"]
    (only,) = hp["env_wrapper"]
    ((wrapper, mirror),) = only.items()
    assert wrapper == "agents.symmetry.CommandMirror"
    assert mirror == {"mirrored": SCRATCH_PPO["mirror_turn"], "straight": SCRATCH_PPO["mirror_straight"]}
    env = dict(hp["env_kwargs"])
    assert env.pop("scenario") == SCRATCH_SCENARIOS.split(",") and env.pop("observation") == "scan"
    task = {"task": {"start_along_route": SCRATCH_PPO["start_along_route"]}}
    assert env == merge_options(merge_options(SCRATCH_ENV, SCRATCH_SCAN_ENV), task)


@pytest.mark.slow
def test_rl_zoo3_trains_with_the_shipped_hyperparameters(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3", reason='the rl-zoo3 route needs the zoo extra: pip install ".[zoo]"')
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "MineNav-v2", "--gym-packages", "mine_nav_env",
        "-conf", str(ROOT / "hyperparams" / "ppo.yml"), "-n", "4096", "--eval-freq", "-1", "--log-folder", str(tmp_path),
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "total_timesteps | 4096" in done.stdout  # one rollout: 256 steps x 16 envs
    (run,) = (tmp_path / "ppo").glob("MineNav-v2_*")
    assert (run / "MineNav-v2.zip").is_file() and (run / "MineNav-v2" / "vecnormalize.pkl").is_file()
