"""Draw three generated roadways of each family that the paper's scenes leave out.

python docs/families/plot_families.py   (writes docs/families/families.png)
"""

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from mine_nav_env import Family, generate

FAMILIES = (Family.Y_JUNCTION, Family.SLASHED_CROSSCUT, Family.NARROW_ROUGH, Family.S_BEND, Family.CLOSE_JUNCTIONS)
EXAMPLES = 3


def main() -> None:
    fig, axes = plt.subplots(EXAMPLES, len(FAMILIES), figsize=(3.4 * len(FAMILIES), 3.2 * EXAMPLES))
    for col, family in enumerate(FAMILIES):
        rng = np.random.default_rng(col)
        for row in range(EXAMPLES):
            scenario, ax = generate(family, rng), axes[row, col]
            for wall in scenario.walls:
                ax.plot(wall[:, 0], wall[:, 1], "k-", lw=0.7)
            ax.plot(scenario.route[:, 0], scenario.route[:, 1], "-", color="tab:blue", lw=0.8)
            ax.plot(*scenario.start[:2], "^", color="tab:green", ms=5)
            for j in scenario.junctions:
                ax.plot(*j.centre, "o", color="tab:red", ms=3)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            width = f"{scenario.width:.1f} m" + (
                f", sigma {scenario.roughness.sigma:.2f} m" if scenario.roughness else ""
            )
            ax.set_title(f"{family.value} ({width})", fontsize=8)
    fig.suptitle("route (blue) from the start (green), junction centres (red); nominal walls", fontsize=9)
    fig.tight_layout()
    out = Path(__file__).with_name("families.png")
    fig.savefig(out, dpi=80)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
