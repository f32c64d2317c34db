"""The shipped recipe over seeds against the PID: a table per tier and a figure.

    python docs/reports/2026-12-24-seeds/scripts/over_seeds.py BASELINES.json SEED.json... --out DIR \
        [--also OTHER.json...]

``BASELINES.json``: ``agents.evaluate --controller pid --controller oracle`` on the three tiers.
Each ``SEED.json`` (one or more per seed, ``s0_families.json s0_files.json``: grouped by the
``sN_`` prefix of the name) holds one policy's evaluation. Per tier: each seed's success over the
tier (families: the mean over families; files: over all files), the IQM over seeds with its 95 %
bootstrap interval (``mine_nav_tools.statistics``), the IQM minus the PID's with its interval, and
per scenario the IQM, the PID and the issue's targets; ``--also``: one more controller's tiers.
"""

from __future__ import annotations

import argparse
import json
import re
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mine_nav_tools.statistics import iqm_estimate

TIERS = ("families", "validation", "test")
ALL = "all files"


def policy_tiers(path: Path) -> dict[str, dict[str, dict]]:
    """tier -> scenario -> row of the one controller an ``agents.evaluate`` JSON holds."""
    tiers = {}
    for name, t in json.loads(path.read_text())["tiers"].items():
        rows = t["results"]
        (controller,) = {c for r in rows.values() for c in r}
        tiers[name] = {sc: r[controller] for sc, r in rows.items()}
    return tiers


def load_seeds(paths: list[Path]) -> dict[int, dict[str, dict[str, dict]]]:
    """seed -> tier -> scenario -> the policy's row, from files named ``sN_*.json``."""
    seeds: dict[int, dict[str, dict]] = defaultdict(dict)
    for path in paths:
        match = re.match(r"s(\d+)_", path.name)
        if match is None:
            raise SystemExit(f"{path}: name it sN_....json (N the seed)")
        seeds[int(match.group(1))].update(policy_tiers(path))
    missing = {s: [t for t in TIERS if t not in tiers] for s, tiers in seeds.items()}
    if any(missing.values()):
        raise SystemExit(f"tiers missing: {missing}")
    return dict(sorted(seeds.items()))


def tier_value(rows: dict[str, dict], key: str) -> float:
    """Over a tier: the 'all files' row where there is one, else the mean over scenarios."""
    return rows[ALL][key] if ALL in rows else float(np.mean([r[key] for r in rows.values()]))


def ci(e) -> str:
    return f"{100 * e.value:.0f} % [{100 * e.low:.0f}, {100 * e.high:.0f}]"


def load_other(paths: list[Path]) -> dict[str, dict]:
    """tier -> scenario -> row of one more controller (``--also``), on whichever tiers it has."""
    return {name: rows for path in paths for name, rows in policy_tiers(path).items()}


def also_table(other: dict[str, dict], pid: dict[str, dict], label: str) -> str:
    rows = [f"\n{label}:\n", "| tier | success | PID | artic. rate / PID | speed / PID |", "|---|---|---|---|---|"]
    for t in TIERS:
        if t in other:
            rows.append(
                f"| {t} | {100 * tier_value(other[t], 'success_rate'):.0f} % | {100 * tier_value(pid[t], 'success_rate'):.0f} % | "
                f"{tier_value(other[t], 'articulation_rate'):.2f} / {tier_value(pid[t], 'articulation_rate'):.2f} | "
                f"{tier_value(other[t], 'mean_speed'):.2f} / {tier_value(pid[t], 'mean_speed'):.2f} |"
            )
    return "\n".join(rows) + "\n"


def tables(seeds: dict[int, dict], pid: dict[str, dict]) -> str:
    n = len(seeds)
    out = [
        f"Seeds: {', '.join(map(str, seeds))} (n = {n}). Brackets: 95 % percentile-bootstrap intervals over seeds.\n"
    ]
    head = (
        "| tier | "
        + " | ".join(f"seed {s}" for s in seeds)
        + " | IQM | PID | IQM - PID | artic. rate IQM / PID | speed IQM / PID |"
    )
    out += [head, "|" + "---|" * (head.count("|") - 1)]
    for t in TIERS:
        rates = np.array([tier_value(seeds[s][t], "success_rate") for s in seeds])
        p = tier_value(pid[t], "success_rate")
        est, diff = iqm_estimate(rates), iqm_estimate(rates - p)
        sig = " (significant)" if diff.significant else ""
        art = iqm_estimate(np.array([tier_value(seeds[s][t], "articulation_rate") for s in seeds])).value
        spd = iqm_estimate(np.array([tier_value(seeds[s][t], "mean_speed") for s in seeds])).value
        cells = [f"{100 * r:.0f} %" for r in rates]
        out.append(
            f"| {t} | " + " | ".join(cells) + f" | {ci(est)} | {100 * p:.0f} % | "
            f"{100 * diff.value:+.0f} [{100 * diff.low:+.0f}, {100 * diff.high:+.0f}]{sig} | "
            f"{art:.2f} / {tier_value(pid[t], 'articulation_rate'):.2f} | "
            f"{spd:.2f} / {tier_value(pid[t], 'mean_speed'):.2f} |"
        )
    for t in TIERS:
        floor = 0.97 if t == "families" else 0.90
        out += [
            f"\n{t}: per scenario (target: each ≥ {floor:.0%}, and at most half the PID's failures where it fails > 2 %)\n",
            "| scenario | " + " | ".join(f"s{s}" for s in seeds) + " | IQM | PID | seeds meeting both |",
            "|" + "---|" * (n + 4),
        ]
        for sc in pid[t]:
            if sc == ALL:
                continue
            r = np.array([seeds[s][t][sc]["success_rate"] for s in seeds])
            p = pid[t][sc]["success_rate"]
            ok = (r >= floor) & ((1 - p <= 0.02) | (1 - r <= 0.5 * (1 - p)))
            out.append(
                f"| {sc} | " + " | ".join(f"{100 * x:.0f}" for x in r)
                + f" | {ci(iqm_estimate(r))} | {100 * p:.0f} | {int(ok.sum())} of {n} |"
            )  # fmt: skip
    return "\n".join(out) + "\n"


def figure(seeds: dict[int, dict], pid: dict[str, dict], oracle: dict[str, dict], path: Path) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(15, 5))
    for ax, t in zip(axes, TIERS, strict=True):
        names = [sc for sc in pid[t] if sc != ALL] + ([ALL] if ALL in pid[t] else [])
        y = np.arange(len(names))[::-1]
        for k, s in enumerate(seeds):
            rates = [seeds[s][t][sc]["success_rate"] for sc in names]
            ax.scatter(rates, y + 0.12 * (k - (len(seeds) - 1) / 2), s=10, color="tab:blue", alpha=0.6,
                       label="PPO seeds" if k == 0 else None)  # fmt: skip
        iqms = [iqm_estimate(np.array([seeds[s][t][sc]["success_rate"] for s in seeds])).value for sc in names]
        ax.scatter(iqms, y, marker="|", s=160, color="tab:blue", label="PPO IQM")
        ax.scatter([pid[t][sc]["success_rate"] for sc in names], y, marker="x", color="tab:red", label="PID")
        ax.scatter([oracle[t][sc]["success_rate"] for sc in names], y, marker=".", color="0.4", label="oracle")
        ax.set_yticks(y, [n.replace("_", " ") for n in names], fontsize=7)
        ax.set_xlim(-0.03, 1.03)
        ax.set_title(t)
        ax.set_xlabel("success rate")
        ax.grid(axis="x", alpha=0.3)
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("baselines", type=Path)
    ap.add_argument("seeds", type=Path, nargs="+")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--also", type=Path, nargs="*", default=[], help="one more controller's evaluations")
    ap.add_argument("--also-label", default="the median of the seeds' actions")
    args = ap.parse_args()
    base = json.loads(args.baselines.read_text())["tiers"]
    pid = {t: {sc: r["pid"] for sc, r in base[t]["results"].items()} for t in TIERS}
    oracle = {t: {sc: r["oracle"] for sc, r in base[t]["results"].items()} for t in TIERS}
    seeds = load_seeds(args.seeds)
    args.out.mkdir(parents=True, exist_ok=True)
    text = tables(seeds, pid)
    if args.also:
        text += also_table(load_other(args.also), pid, args.also_label)
    (args.out / "tables.md").write_text(text)
    figure(seeds, pid, oracle, args.out / "seeds.png")
    print(text)


if __name__ == "__main__":
    main()
