"""Held-out success of a training run's checkpoints, added to the curves JSON that plot_heldout.py draws.

    python docs/scratch/heldout_checkpoints.py RUN LABEL CURVES.json [--every 250000] [--episodes 30]

RUN is a ``train.py`` output directory (``checkpoints/`` and ``final/meta.json``); every checkpoint
at a multiple of ``--every`` steps drives the same ``--episodes`` episodes per family (seeds
4000, 4001, ...) as the run's policy drives: each checkpoint becomes a policy directory of its own
beside the checkpoints (``RUN/heldout/STEPS``, the run's ``meta.json`` with it).
"""

import argparse
import json
import shutil
from pathlib import Path

from agents.evaluate import evaluate

FAMILIES = ["turn", "intersection", "multi_intersection"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("label")
    ap.add_argument("curves", type=Path)
    ap.add_argument("--every", type=int, default=250_000)
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--seed", type=int, default=4000)
    args = ap.parse_args()
    points = {}
    checkpoints = {int(model.stem.split("_")[1]): model for model in (args.run / "checkpoints").glob("ppo_*_steps.zip")}
    for steps, model in sorted(checkpoints.items()):
        if steps % args.every:
            continue
        policy = args.run / "heldout" / str(steps)
        policy.mkdir(parents=True, exist_ok=True)
        shutil.copy(model, policy / "model.zip")
        shutil.copy(args.run / "checkpoints" / f"ppo_vecnormalize_{steps}_steps.pkl", policy / "vecnormalize.pkl")
        shutil.copy(args.run / "final" / "meta.json", policy / "meta.json")
        results = evaluate([f"ppo:{policy}"], FAMILIES, args.episodes, args.seed, progress=False)
        points[str(steps)] = {family: next(iter(results[family].values()))["success_rate"] for family in FAMILIES}
        print(steps, points[str(steps)], flush=True)
    curves = json.loads(args.curves.read_text()) if args.curves.is_file() else {}
    curves[args.label] = points
    args.curves.write_text(json.dumps(curves, indent=1))


if __name__ == "__main__":
    main()
