"""A random search over the openings finder's settings, judged on tuning seeds.

    python docs/scratch/openings_search.py [--candidates 120] [--seed 100] [--json PATH]

Each candidate (the detector's defaults first) is judged as ``python -m mine_nav_tools.openings``
judges it, on 200 poses per family from ``--seed`` (the README's figures use seed 0, so these
are other roadways). Printed best first: detection per junction family, bearing RMS from 5 m,
axis RMS, the plain drifts' false-opening rates, and the settings; candidates with a false
opening in more than 2 % of a plain drift's scans rank last. Two worker processes.
"""

from __future__ import annotations

import argparse
import json
import random
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from detector import OpeningsConfig
from mine_nav_env.sim.lidar import LidarConfig
from mine_nav_tools import openings as judge

POSES = 200


def evaluate(job: tuple[dict, int]) -> dict:
    settings, seed = job
    # the search ran before resume_margin existed (and it may not exceed through_margin)
    cfg, lidar = OpeningsConfig(**{"resume_margin": 0.0, **settings}), LidarConfig()
    by_family, by_drift = judge.judge_all(POSES, seed, lidar, cfg)
    junctions, plain = list(by_family.values()), list(by_drift.values())
    return {
        "settings": settings,
        "detected": [j["detected_rate"] for j in junctions],
        "bearing_from_5m_deg": [j["bearing_rms_from_5m_deg"] for j in junctions],
        "axis_rms_deg": [j["axis_rms_deg"] for j in junctions],
        "false_plain": [p["false_opening_scan_rate"] for p in plain],
    }


def candidates(n: int, rnd: random.Random) -> list[dict]:
    out: list[dict] = [{}]
    for _ in range(n - 1):
        out.append(
            {
                "through_margin": round(rnd.uniform(0.25, 0.8), 2),
                "corner_slack": round(rnd.uniform(0.5, 3.0), 2),
                "min_line_length": round(rnd.uniform(0.8, 2.5), 2),
                "end_fit_length": round(rnd.choice([0.0, rnd.uniform(1.5, 5.0)]), 2),
                "min_depth": round(rnd.uniform(0.6, 2.5), 2),
                "grazing_slope": round(rnd.uniform(0.0, 4.0), 2),
                "merge_distance": round(rnd.uniform(0.8, 3.0), 2),
                "min_line_distance": round(rnd.uniform(0.5, 1.5), 2),
            }
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--candidates", type=int, default=120)
    ap.add_argument("--seed", type=int, default=100)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    with Pool(2) as pool:
        rows = pool.map(evaluate, [(c, args.seed) for c in candidates(args.candidates, random.Random(args.seed))])
    rows.sort(key=lambda r: -float(np.mean(r["detected"])) if max(r["false_plain"]) <= 0.02 else 1.0)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    for r in rows[:10]:
        print(
            "detected", [round(100 * x, 1) for x in r["detected"]], "bearing>=5m", [round(x, 1) for x in r["bearing_from_5m_deg"]],
            "axis", [round(x, 1) for x in r["axis_rms_deg"]], "false plain", [round(100 * x, 1) for x in r["false_plain"]],
            r["settings"] or "defaults",
        )  # fmt: skip


if __name__ == "__main__":
    main()
