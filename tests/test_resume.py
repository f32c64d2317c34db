"""A training run killed outright goes on from its newest checkpoint and ends as if never stopped."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agents.policy import PolicyFileError
from agents.ppo import resume_point

ROOT = Path(__file__).parents[1]
TRAIN = [
    sys.executable, str(ROOT / "train.py"), "--policy", "scratch", "--observation", "scan", "--timesteps", "3072",
    "--n-envs", "2", "--eval-freq", "1024", "--eval-episodes", "1", "--checkpoint-freq", "1024",
    "--report-tiers", "families", "--report-families", "straight", "--report-episodes", "1", "--scenarios", "straight",
    "--no-progress", "--ppo-n-steps", "256",
    "--ppo-batch-size", "256",
]  # fmt: skip


def _wait_for(path_glob: Path, pattern: str, timeout: float, process: subprocess.Popen) -> None:
    deadline = time.time() + timeout
    while not list(path_glob.glob(pattern)):
        if process.poll() is not None:
            raise AssertionError(f"training ended (status {process.returncode}) before {pattern} appeared")
        if time.time() > deadline:
            raise AssertionError(f"no {pattern} within {timeout} s")
        time.sleep(0.2)


@pytest.mark.slow
def test_a_run_killed_by_sigkill_resumes_from_its_newest_checkpoint(tmp_path: Path) -> None:
    run = tmp_path / "runs" / "killed"
    argv = [*TRAIN, "--out", str(tmp_path / "runs"), "--name", "killed"]
    process = subprocess.Popen(argv, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _wait_for(run / "checkpoints", "ppo_vecnormalize_1024_steps.pkl", 300, process)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert not (run / "final").exists(), "killed before the end"
    point = resume_point(run)
    assert point.steps >= 1024 and point.stats is not None
    done = subprocess.run([*TRAIN, "--resume", str(run)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    meta = json.loads((run / "final" / "meta.json").read_text())
    assert meta["steps"] == 3072
    steps = [p["steps"] for p in json.loads((run / "eval_curve.json").read_text())]
    assert steps == [1024, 2048, 3072], "the curve has no gap and no repeated point"
    assert (run / "report.md").is_file() and (run / "results.json").is_file()


def test_resume_points_name_what_they_looked_for(tmp_path: Path) -> None:
    with pytest.raises(PolicyFileError, match=r"no checkpoint to resume.*checkpoints.*ppo_N_steps\.zip"):
        resume_point(tmp_path)
    with pytest.raises(PolicyFileError, match="no such checkpoint"):
        resume_point(tmp_path / "checkpoints" / "ppo_1000_steps.zip")
    (tmp_path / "checkpoints").mkdir()
    (tmp_path / "checkpoints" / "ppo_1000_steps.zip").write_bytes(b"")
    (tmp_path / "checkpoints" / "ppo_3000_steps.zip").write_bytes(b"")
    (tmp_path / "eval_curve.json").write_text(json.dumps([{"steps": s, "mean_return": 0.0} for s in (1000, 2000)]))
    point = resume_point(tmp_path)
    assert point.steps == 3000 and point.stats is None and [p["steps"] for p in point.curve] == [1000, 2000]
    assert [p["steps"] for p in resume_point(tmp_path / "checkpoints" / "ppo_1000_steps.zip").curve] == [1000]
