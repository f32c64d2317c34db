"""Draw generated roadways of every family: a page to see what an env version lays.

python -m mine_nav_tools.families [--env-version N] [--examples 3] [--seed 0] [--out docs/images/families.png]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mine_nav_common.cli import ArgumentParser
from mine_nav_env import FAMILIES, generate
from mine_nav_env.config import LATEST_VERSION, VERSIONS, roadway_config


def draw(version: int, examples: int, seed: int, out: Path) -> Path:
    """``examples`` roadways of each family (a column each) as ``version`` lays them, to ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    roadway = roadway_config(version)
    fig, axes = plt.subplots(examples, len(FAMILIES), figsize=(2.6 * len(FAMILIES), 2.6 * examples), squeeze=False)
    for col, family in enumerate(FAMILIES):
        rng = np.random.default_rng(seed + col)
        for row in range(examples):
            scenario, ax = generate(family, rng, roadway), axes[row, col]
            for wall in scenario.walls:
                ax.plot(wall[:, 0], wall[:, 1], "k-", lw=0.6)
            ax.plot(scenario.route[:, 0], scenario.route[:, 1], "-", color="tab:blue", lw=0.7)
            ax.plot(*scenario.start[:2], "^", color="tab:green", ms=4)
            for j in scenario.junctions:
                ax.plot(*j.centre, "o", color="tab:red", ms=2.5)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"{family} ({scenario.width:.1f} m)", fontsize=7)
    fig.suptitle(
        f"MineNav-v{version}'s families, seeds {seed}+: route (blue) from the start (green), junction centres (red)",
        fontsize=9,
    )
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=80)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    ap = ArgumentParser(prog=prog or "python -m mine_nav_tools.families", description=__doc__.split("\n\n")[0])
    ap.add_argument("--env-version", type=int, choices=sorted(VERSIONS), default=LATEST_VERSION)
    ap.add_argument("--examples", type=int, default=3, help="roadways per family")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("docs/images/families.png"))
    args = ap.parse_args(argv)
    if args.examples < 1:
        ap.error("--examples must be >= 1")
    print(f"wrote {draw(args.env_version, args.examples, args.seed, args.out)}")


if __name__ == "__main__":
    main()
