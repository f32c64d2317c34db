"""Ray's overhead: the comparison's 4 trials (edges and scan, 2 seeds) of a tiny budget through
``train.py compare --ray`` (a local Ray started with the machine's CPUs, one CPU per trial)
against the same 4 trainings run two at a time by hand (two ``train.py`` processes at once, twice),
measured in the same run. Prints both wall times, their ratio (target <= 1.3) and whether the
trials' learning curves are equal.

    python benchmarks/bench_ray.py [--timesteps 16384]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).parents[1]


def settings(timesteps: int) -> list[str]:
    return [
        "--timesteps", str(timesteps), "--eval-freq", str(timesteps // 2), "--n-envs", "1",
        "--dagger-iterations", "2", "--dagger-steps-per-iteration", "1024", "--dagger-critic-warmup-steps", "0",
        "--eval-episodes", "2", "--eval-scenarios", "straight", "--no-progress",
    ]  # fmt: skip


def _train_by_hand(observation: str, seed: int, out: Path, common: list[str]) -> subprocess.Popen:
    command = [sys.executable, "train.py", "--observation", observation, "--seed", str(seed), "--policy", "dagger"]
    return subprocess.Popen(
        [*command, "--out", str(out), *common], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--timesteps", type=int, default=16384)
    args = ap.parse_args()
    common = settings(args.timesteps)
    runs = [(o, s) for o in ("edges", "scan") for s in (0, 1)]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        t0 = time.perf_counter()
        for pair in (runs[:2], runs[2:]):
            procs = [_train_by_hand(o, s, out / "hand", common) for o, s in pair]
            if any(p.wait() for p in procs):
                sys.exit("a training by hand failed")
        by_hand = time.perf_counter() - t0
        t0 = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "train.py", "compare", "--ray", "--seeds", "0,1", "--out", str(out / "ray"), *common],
            cwd=ROOT, capture_output=True, text=True,
        )  # fmt: skip
        if done.returncode:
            sys.exit(f"the Ray comparison failed:\n{done.stderr[-3000:]}")
        through_ray = time.perf_counter() - t0
        same = all(
            json.loads((out / "hand" / f"{o}-s{s}" / "eval_curve.json").read_text())
            == json.loads((out / "ray" / "compare" / f"{o}-s{s}" / "eval_curve.json").read_text())
            for o, s in runs
        )
    print(f"4 trials of {args.timesteps} PPO steps (after a short DAgger), 2 CPUs")
    print(f"  two at a time by hand      {by_hand:7.1f} s")
    print(f"  through Ray (compare --ray) {through_ray:6.1f} s   = {through_ray / by_hand:.2f}x   (target <= 1.3x)")
    print(f"  the same learning curves: {same}")


if __name__ == "__main__":
    main()
