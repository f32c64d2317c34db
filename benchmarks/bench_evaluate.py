"""Evaluation on every core: ``agents.evaluate.evaluate`` of the PID over six families, on one
worker process against ``--workers`` of them, in one run, and whether the results are the same.

Target (issue 43): a 100-episode, six-family PID evaluation >= 1.7x faster on 2 cores.
A one-episode run warms up first (imports, compiled kernels); then the two runs alternate
``--rounds`` times, and the ratio is of the medians.

    python benchmarks/bench_evaluate.py [--episodes 100] [--workers 2] [--rounds 1]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from agents.evaluate import evaluate
from mine_nav_common.parallel import default_workers

FAMILIES = ("straight", "turn", "intersection", "multi_intersection", "y_junction", "s_bend")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=100, help="episodes over the six families")
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--rounds", type=int, default=1)
    args = ap.parse_args()
    per_family = max(1, args.episodes // len(FAMILIES))
    times: dict[int, list[float]] = {1: [], args.workers: []}
    results: dict[int, str] = {}
    evaluate(["pid"], FAMILIES, 1, seed=0, progress=False)  # warm-up: imports, compiled kernels
    for _ in range(args.rounds):
        for workers in times:
            t = time.perf_counter()
            r = evaluate(["pid"], FAMILIES, per_family, seed=1000, progress=False, workers=workers)
            times[workers].append(time.perf_counter() - t)
            results[workers] = json.dumps(r, sort_keys=True)
    one, many = (float(np.median(times[w])) for w in times)
    print(f"PID, {per_family} episodes on each of {', '.join(FAMILIES)} ({per_family * len(FAMILIES)} in all)")
    print(f"  1 worker    {one:7.1f} s")
    print(f"  {args.workers} workers   {many:7.1f} s   = {one / many:.2f}x faster  (target >= 1.7x on 2 cores)")
    print(f"  the same results: {results[1] == results[args.workers]}")


if __name__ == "__main__":
    main()
