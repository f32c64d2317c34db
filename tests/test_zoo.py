"""The rl-zoo3 route: the shipped hyperparameters train MineNav with rl-zoo3's own command."""

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rl_zoo3", reason='the rl-zoo3 route needs the zoo extra: pip install ".[zoo]"')

ROOT = Path(__file__).parents[1]


@pytest.mark.slow
def test_rl_zoo3_trains_with_the_shipped_hyperparameters(tmp_path: Path) -> None:
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "MineNav-v2", "--gym-packages", "mine_nav_env",
        "-conf", str(ROOT / "hyperparams" / "ppo.yml"), "-n", "2048", "--eval-freq", "-1", "--log-folder", str(tmp_path),
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "total_timesteps | 2048" in done.stdout
    (run,) = (tmp_path / "ppo").glob("MineNav-v2_*")
    assert (run / "MineNav-v2.zip").is_file() and (run / "MineNav-v2" / "vecnormalize.pkl").is_file()
