"""Held-out success of the from-scratch runs' checkpoints against steps, one panel per family.

    python docs/scratch/plot_heldout.py docs/scratch/heldout_curves.json docs/scratch/heldout_curves.png

The JSON maps a run's label to {steps: {family: success}}: each checkpoint over the same 30
episodes per family (seeds 4000-4029), driven as the run's policy drives (behind its latched mirror
where it has one, on the machine it was trained for). Labels "GROUP, seed N" are one group's seeds:
thin lines each, a thick line for their mean. Groups whose label begins with "before" are faint.
"""

import collections
import json
import sys

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

FAMILIES = ("turn", "intersection", "multi_intersection")


def main() -> None:
    runs = json.loads(open(sys.argv[1]).read())
    groups: dict[str, list[dict]] = collections.defaultdict(list)
    for label, points in runs.items():
        groups[label.split(", seed")[0]].append(points)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.8), sharey=True)
    for ax, family in zip(axes, FAMILIES, strict=True):
        colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for (group, seeds), colour in zip(groups.items(), colours[: len(groups)], strict=True):
            faint = 0.35 if group.startswith("before") else 1.0
            common = sorted(set.intersection(*(set(p) for p in seeds)), key=int)
            x = [int(s) / 1e6 for s in common]
            curves = np.array([[p[s][family] for s in common] for p in seeds])
            if len(seeds) > 1:
                for curve in curves:
                    ax.plot(x, curve, color=colour, lw=0.8, alpha=0.35 * faint)
            name = f"{group} (mean of {len(seeds)} seeds)" if len(seeds) > 1 else group
            ax.plot(x, curves.mean(axis=0), color=colour, lw=2, marker="o", ms=3, alpha=faint, label=name)
        ax.set_title(family, fontsize=10)
        ax.set_xlabel("PPO steps (millions)")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("held-out success (30 episodes)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=2)
    fig.suptitle("PPO from scratch on MineNav-v2: the same held-out episodes at every point", fontsize=10)
    fig.tight_layout(rect=(0, 0.15, 1, 1))
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
