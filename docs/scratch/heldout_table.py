"""The README's held-out table rows, and the IQM difference of final policies between groups.

    python docs/scratch/heldout_table.py lin scanm stall both     # a best and a final row per group
    python docs/scratch/heldout_table.py lin --against scanm      # lin's finals - scanm's finals (and - its best)
    python docs/scratch/heldout_table.py lin msu --plot OUT.png    # and each seed's final policy, a dot per seed
    python docs/scratch/heldout_table.py lin cos --metric articulation_effort   # another column of the JSONs

A group is the ``docs/scratch/heldout_GROUP-sN.json`` files (``python -m agents.evaluate
--controller ppo:RUN/best --controller ppo:RUN/final ... --json``), one per seed, in seed order.
"""

import argparse
import json
from pathlib import Path

import numpy as np

from mine_nav_tools.statistics import iqm_difference

HERE = Path(__file__).parent
FAMILIES = ("straight", "turn", "intersection", "multi_intersection")
TARGETS = (0.98, 0.98, 0.90, 0.90)


def success(group: str, family: str, best: bool, metric: str = "success_rate") -> np.ndarray:
    """Each seed's success rate (or another ``metric`` of the JSONs) on ``family``, of its ``best/``
    or its final policy."""
    rates = []
    for path in sorted(HERE.glob(f"heldout_{group}-s*.json"), key=lambda p: int(p.stem.rsplit("-s", 1)[1])):
        results = json.loads(path.read_text())["results"][family]
        (key,) = [k for k in results if k.endswith("-best") == best]
        rates.append(results[key][metric])
    if not rates:
        raise SystemExit(f"no docs/scratch/heldout_{group}-s*.json")
    return np.array(rates)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("groups", nargs="+")
    ap.add_argument("--against", help="print each group's finals minus this group's finals and best")
    ap.add_argument("--plot", help="draw each seed's final policy, per family and group, with the IQM and the targets")
    ap.add_argument(
        "--metric", default="success_rate", help="the rows' metric (e.g. articulation_effort: mean |steering action|)"
    )
    args = ap.parse_args()
    success_rows = args.metric == "success_rate"
    if not success_rows and (args.against or args.plot):
        ap.error("--against and --plot are of success rates: leave out --metric")
    if args.plot:
        plot(args.groups, args.plot)
    for group in args.groups:
        if args.against:
            for best in (False, True):
                for family in FAMILIES:
                    d = iqm_difference(success(group, family, False), success(args.against, family, best), seed=0)
                    print(f"{group} final - {args.against} {'best' if best else 'final'}, {family}: "
                          f"{d.value:+.2f} [{d.low:+.2f}, {d.high:+.2f}] {'significant' if d.significant else ''}")  # fmt: skip
            continue
        for best in (True, False):
            cells = []
            for family in FAMILIES:
                values = success(group, family, best, args.metric)
                if success_rows:
                    percent = [round(100 * r) for r in values]
                    cells.append(" / ".join(map(str, percent)) + f" (**{np.mean(percent):.0f}**)")
                else:
                    cells.append(" / ".join(f"{v:.2f}" for v in values))
            row = f"{group}, {'best' if best else 'final'}" + ("" if success_rows else f", {args.metric}")
            print(f"| {row} | " + " | ".join(cells) + " |")


def plot(groups: list[str], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mine_nav_tools.statistics import iqm_estimate

    fig, axes = plt.subplots(1, len(FAMILIES), figsize=(3.2 * len(FAMILIES), 4), sharey=True)
    for ax, family, target in zip(axes, FAMILIES, TARGETS, strict=True):
        for x, group in enumerate(groups):
            rates = 100 * success(group, family, False)
            jitter = np.linspace(-0.15, 0.15, len(rates))
            ax.scatter(x + jitter, rates, s=18, alpha=0.7)
            est = iqm_estimate(rates / 100, seed=0)
            ax.errorbar(x, 100 * est.value, yerr=[[100 * (est.value - est.low)], [100 * (est.high - est.value)]],
                        fmt="_", color="black", markersize=18, capsize=4)  # fmt: skip
        ax.axhline(100 * target, color="red", lw=0.8, ls="--")
        ax.set_xticks(range(len(groups)), groups, rotation=30)
        ax.set_title(family)
        ax.set_ylim(0, 102)
    axes[0].set_ylabel("held-out success, % (100 episodes; a dot per seed)")
    fig.suptitle("PPO from scratch, final policies: each seed, the IQM over seeds (95 % bootstrap), the target (red)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
