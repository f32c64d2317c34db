"""Held-out success of the from-scratch runs' checkpoints against steps, one panel per family.

    python docs/scratch/plot_heldout.py docs/scratch/heldout_curves.json docs/scratch/heldout_curves.png

The JSON maps a run's label to {steps: {family: success}}: each checkpoint every 0.5M steps over
the same 30 episodes per family (seeds 4000-4029), driven as the run's policy drives (behind its
latched mirror where it has one).
"""

import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main() -> None:
    runs = json.loads(open(sys.argv[1]).read())
    families = ["turn", "intersection", "multi_intersection"]
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.6), sharey=True)
    for ax, family in zip(axes, families, strict=True):
        for label, points in runs.items():
            steps = sorted(points, key=int)
            ax.plot([int(s) / 1e6 for s in steps], [points[s][family] for s in steps], marker="o", ms=3, label=label)
        ax.set_title(family, fontsize=10)
        ax.set_xlabel("PPO steps (millions)")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("held-out success (30 episodes)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=2)
    fig.suptitle(
        "PPO from scratch on MineNav-v2 edges: one seed per run, the same episodes at every point", fontsize=10
    )
    fig.tight_layout(rect=(0, 0.13, 1, 1))
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
