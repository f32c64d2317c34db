"""Check the family-tuned PID's finalists on a tier of files.

    python docs/reports/2026-12-23-generalisation/scripts/pid_finalists.py TUNE_JSON [--top 6]
        [--tier validation] [--candidate N]

TUNE_JSON is what ``python -m agents.tune_pid --json`` wrote (candidates scored on families alone).
Prints, for the ``--top`` candidates by that score (or the one ``--candidate``), the families'
success beside the success over the tier's files (10 episodes each).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agents.evaluate import evaluate_tier, tier
from agents.pid import PIDGains


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("tune_json", type=Path)
    ap.add_argument("--top", type=int, default=6)
    ap.add_argument("--tier", choices=["validation", "test"], default="validation")
    ap.add_argument("--candidate", type=int, help="only this candidate")
    args = ap.parse_args(argv)
    rows = sorted(json.loads(args.tune_json.read_text())["rows"], key=lambda r: -r["result"]["score"])
    if args.candidate is not None:
        rows = [r for r in rows if r["candidate"] == args.candidate]
    print(f"candidate  families  {args.tier} files")
    for row in rows[: args.top]:
        gains = PIDGains.from_saved(row["gains"])
        files = evaluate_tier(tier(args.tier), ["pid"], pid_gains=gains, progress=False)["all files"]["pid"]
        print(f"{row['candidate']:>9d}  {row['result']['success']:8.1%}  {files['success_rate']:.1%}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
