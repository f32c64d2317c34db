"""Random search over the PID follower's gains on generated families, at training seeds.

    python -m agents.tune_pid [--candidates 48] [--episodes 20] [--families a,b] [--workers N]
        [--space FILE.yaml] [--json runs/tune_pid.json] [--env-version N]

Each candidate drives ``--episodes`` roadways of every family (seeds 10000+, apart from the
held-out seeds 4000+ and the validation and test files, which no tuning sees); its score is the
mean success rate over the families minus 0.02 x the mean lateral error RMS (m). Candidate 0 is
the gains of today; the others draw every gain of ``SPACE`` (or the ``--space`` file's, the same
form: ``{plan: {turn_delay: [7, 11]}}``) uniformly. The best candidates are printed as a table and
written, with every candidate's per-family figures, to ``--json``.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from enum import Enum
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from mine_nav_common.atomic import write_text
from mine_nav_common.cli import ArgumentParser
from mine_nav_common.parallel import default_workers, run_tasks
from mine_nav_env.config import VERSIONS, env_id

from .evaluate import HELD_OUT_FAMILIES, make_controller, run_episode
from .pid import GROUPS, PIDGains

TUNING_SEED = 10_000
"""The first seed of the tuning episodes."""
SPACE: dict[str, dict[str, tuple[float, float]]] = {
    "loop": {"kp": (0.25, 0.5), "look_ahead": (4.0, 7.0)},
    "speed": {"slow": (1.2, 2.0)},
    "plan": {
        "mouth_ahead": (0.5, 2.0),
        "turn_delay": (6.0, 11.0),
        "pursuit_distance": (4.0, 7.0),
        "branch_freeze": (2.0, 6.0),
        "turn_shift": (0.3, 1.0),
        "line_lead": (1.5, 5.0),
        "square_cone_deg": (0.0, 20.0),
        "turn_radius": (4.0, 12.0),
    },
    "blind": {"clearance": (2.0, 4.0), "probe": (2.0, 4.0)},
    "shield": {"margin": (0.2, 0.5)},
}
"""The gains searched, by concern, each a (lo, hi) range drawn uniformly."""


def score(gains: PIDGains, families: list[str], episodes: int, version: str) -> dict[str, Any]:
    """Success rate and lateral RMS per family for one set of gains, and the score."""
    out: dict[str, Any] = {}
    for family in families:
        env = gym.make(version, scenario=family, observation="both")  # the PID reads the raw scan
        pid = make_controller("pid", env, gains)
        eps = [run_episode(env, pid, TUNING_SEED + i) for i in range(episodes)]
        out[family] = {
            "success": float(np.mean([e["success"] for e in eps])),
            "lateral_rms": float(np.sqrt(np.mean([e["lateral_rms"] ** 2 for e in eps]))),
        }
        env.close()
    success = np.mean([out[f]["success"] for f in families])
    out["score"] = float(success - 0.02 * np.mean([out[f]["lateral_rms"] for f in families]))
    out["success"] = float(success)
    return out


def candidates(n: int, space: dict[str, dict[str, tuple[float, float]]], seed: int) -> list[PIDGains]:
    """Today's gains, then ``n - 1`` drawn uniformly from ``space``."""
    rng = np.random.default_rng(seed)
    out = [PIDGains()]
    for _ in range(n - 1):
        changes = {g: {k: float(rng.uniform(*r)) for k, r in fields.items()} for g, fields in space.items()}
        out.append(PIDGains().replace(**changes))
    return out


def changed_flags(gains: PIDGains) -> list[str]:
    """The command-line flags (``--pid-GROUP-FIELD value``) that set ``gains`` where they differ
    from the defaults."""
    ours, defaults = asdict(gains), asdict(PIDGains())
    return [
        f"--pid-{group}-{name.replace('_', '-')} {value.value if isinstance(value, Enum) else round(value, 3)}"
        for group, fields in ours.items()
        for name, value in fields.items()
        if value != defaults[group][name]
    ]


def load_space(path: Path) -> dict[str, dict[str, tuple[float, float]]]:
    """A search space file: concerns of ``PIDGains`` mapping gains to [lo, hi]; checked whole."""
    import yaml

    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict) or not set(data) <= set(GROUPS):
        raise ValueError(f"{path}: must map concerns {list(GROUPS)} to gains and [lo, hi] ranges")
    space = {}
    for concern, fields in data.items():
        space[concern] = {}
        for name, rng in (fields or {}).items():
            if not (isinstance(rng, list) and len(rng) == 2 and rng[0] <= rng[1]):
                raise ValueError(f"{path}: {concern}.{name} must be a [lo, hi] range, got {rng!r}")
            space[concern][name] = (float(rng[0]), float(rng[1]))
        PIDGains().replace(**{concern: {k: lo for k, (lo, _) in space[concern].items()}})  # names and bounds
    return space


def main(argv: list[str] | None = None, prog: str | None = None) -> list[dict[str, Any]]:
    ap = ArgumentParser(prog=prog or "python -m agents.tune_pid", description=__doc__.split("\n\n")[0])
    ap.add_argument("--candidates", type=int, default=48, help="gain sets tried, today's first")
    ap.add_argument("--episodes", type=int, default=20, help="episodes per family and candidate")
    ap.add_argument("--families", default=",".join(HELD_OUT_FAMILIES), help="comma-separated (default: all)")
    ap.add_argument("--space", type=Path, help="a search space YAML (default: agents.tune_pid.SPACE)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the candidates' draws")
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--env-version", type=int, choices=sorted(VERSIONS), help="default: the newest")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    families = [f for f in args.families.split(",") if f]
    bad = [f for f in families if f not in HELD_OUT_FAMILIES]
    if bad:
        ap.error(f"unknown families {bad}; valid: {list(HELD_OUT_FAMILIES)}")
    if args.candidates < 1 or args.episodes < 1 or args.workers < 1:
        ap.error("--candidates, --episodes and --workers must be >= 1")
    try:
        space = load_space(args.space) if args.space else SPACE
    except (OSError, ValueError) as exc:
        ap.error(str(exc))
    version = env_id(args.env_version)
    sets = candidates(args.candidates, space, args.seed)
    results = run_tasks(
        lambda gains: score(gains, families, args.episodes, version), sets, args.workers, lambda g: f"candidate {g}"
    )
    rows = sorted(
        ({"candidate": k, "gains": g.flat(), "result": r} for k, (g, r) in enumerate(zip(sets, results, strict=True))),
        key=lambda row: -row["result"]["score"],
    )
    print(
        f"{version}: {args.candidates} candidates x {len(families)} families x {args.episodes} episodes (seeds {TUNING_SEED}+)"
    )
    print(f"{'rank':>4s} {'cand':>4s} {'score':>6s} {'success':>7s} " + " ".join(f"{f[:10]:>10s}" for f in families))
    for rank, row in enumerate(rows[:10]):
        r = row["result"]
        cells = " ".join(f"{r[f]['success']:10.2f}" for f in families)
        print(f"{rank:4d} {row['candidate']:4d} {r['score']:6.3f} {r['success']:7.3f} {cells}")
    print(
        "the best candidate, as flags of evaluate, show and train:", " ".join(changed_flags(sets[rows[0]["candidate"]]))
    )
    if args.json:
        write_text(
            args.json, json.dumps({"env_id": version, "episodes": args.episodes, "rows": rows}, indent=1, default=str)
        )
    return rows


if __name__ == "__main__":
    main()
