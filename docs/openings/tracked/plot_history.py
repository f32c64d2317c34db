"""Detection rate against the length of approach the openings tracker has seen, per junction family.

    python docs/openings/tracked/plot_history.py

Reads ``history_*m_600.json`` beside it (``python -m mine_nav_tools.openings --poses 600 --history
H --json ...``, the same 600 poses per family at every H) and writes ``history.png``: each scan
alone (H = 0, the pose's own scan on the same poses) and tracked, with 95 % Wilson intervals.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).parent


def wilson(p: float, n: int, z: float = 1.96) -> tuple[float, float]:
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def main() -> None:
    runs = sorted(
        (float(re.search(r"history_([\d.]+)m", f.name)[1]), json.loads(f.read_text()))
        for f in HERE.glob("history_*m_600.json")
    )
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for family, colour in zip(runs[0][1]["junctions"], ("tab:blue", "tab:orange", "tab:green"), strict=True):
        rows = [(0.0, runs[0][1]["junctions"][family]["detected_this_scan_rate"])]
        rows += [(h, r["junctions"][family]["detected_rate"]) for h, r in runs]
        n = runs[0][1]["junctions"][family]["branches_judged"]
        hs, ps = zip(*rows, strict=True)
        lo, hi = zip(*(wilson(p, n) for p in ps), strict=True)
        ax.plot(hs, [100 * p for p in ps], "o-", color=colour, label=f"{family.replace('_', ' ')} ({n} mouths)")
        ax.fill_between(hs, [100 * v for v in lo], [100 * v for v in hi], color=colour, alpha=0.15)
    ax.axhline(95, color="0.4", ls="--", lw=1, label="target 95 %")
    ax.set_xlabel("approach seen by the tracker, m (0: the pose's scan alone)")
    ax.set_ylabel("branch mouths detected, %")
    ax.set_title("Openings tracked across scans: 600 poses per family, seed 0")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "history.png", dpi=110)


if __name__ == "__main__":
    main()
