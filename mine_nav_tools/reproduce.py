"""Reproduce Bi, Duan & Ren (2020), Tables 1-3, on the simulator's six scene families.

    python -m mine_nav_tools.reproduce [--sweep] [--json PATH] [--plots DIR] [--frames N] [--poses N]

Each scene is one fixed-seed roadway with the scanner at a representative pose; its figures
are the mean over ``--frames`` LMS111-like noise draws. Beyond the paper: errors against the
simulator's true walls and the detection rate over ``--poses`` random poses per family.

Tooling above both packages: the simulator (``mine_nav_env.sim``) makes the scans, the detector
(``detector``, which knows nothing of any simulator) reads them. The paper's published figures
ship with this package (``data/bi2020_tables.json``, with their source) or come from ``--paper``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from detector import DetectorConfig, detect
from mine_nav_common.atomic import write_text
from mine_nav_common.cli import ArgumentParser
from mine_nav_env import generate
from mine_nav_env.config import roadway_config
from mine_nav_env.sim.geometry import pose_on_route
from mine_nav_env.sim.lidar import LidarConfig, scan
from mine_nav_env.sim.world import wall_truth

SCENES = {  # paper label -> family; the pose is placed by ``_representative_s``
    "a": "straight",
    "b": "turn",
    "c": "intersection",
    "d": "multi_intersection",
    "e": "irregular_intersection",
    "f": "stope",
}
SCENE_SEED = 2020
SCENE_ROUGHNESS = 0.02  # m: smooth-blasted walls for the paper's tables; the sweep varies it
TABLES = Path(__file__).resolve().parent / "data" / "bi2020_tables.json"  # the paper's figures, with their source


@dataclass
class Frame:
    ranges: np.ndarray
    angles: np.ndarray
    truth: tuple[float, float, float, float]  # left distance, angle, right distance, angle


def _representative_s(family: str, scenario) -> float:
    """Where the paper's figure would stand: beside the feature the scene is named for."""
    j = [jn.s for jn in scenario.junctions]
    if family in ("intersection", "irregular_intersection"):
        return j[0] - 12.0  # approaching the junction, its mouth in view
    if family == "multi_intersection":
        return j[1] - 12.0
    if family == "turn":
        return 12.0  # on the lead-in, the curve beginning 8 m ahead
    if family == "stope":
        return 13.0  # in the access drift, the chamber opening 3 m ahead
    return 0.5 * float(np.hypot(*np.diff(scenario.route, axis=0).T).sum())


PAPER_SCENES_VERSION = 3
"""The env version whose roadways stand for the paper's scenes (v4 lays more varied ones)."""


class SceneScanner:
    """Scans of one scenario from chosen poses, with the true walls at +-90 deg."""

    def __init__(self, family: str, seed: int, roughness: float = SCENE_ROUGHNESS) -> None:
        self.family = family
        # the paper's six scenes are the generator's families as MineNav-v1 to -v3 lay them
        roadway = roadway_config(PAPER_SCENES_VERSION, roughness=roughness)
        self.scenario = generate(family, np.random.default_rng(seed), roadway)
        self.segments = self.scenario.wall_segments()
        self.nominal = self.scenario.wall_segments(rough=False)
        self.lidar = LidarConfig()

    def frame(self, pose: tuple[float, float, float], rng: np.random.Generator, lidar=None) -> Frame:
        cfg = lidar or self.lidar
        ranges = scan(self.segments, pose, cfg, rng)
        truth = wall_truth(self.nominal, pose[0], pose[1], pose[2], cfg.range_max)
        return Frame(ranges, cfg.angles, truth)


def _errors(res, truth) -> list[tuple[float, float]]:
    """(distance error m, angle error rad) per side found that has a true wall."""
    out = []
    for line, (d, a) in ((res.left, truth[0:2]), (res.right, truth[2:4])):
        if line is None or not math.isfinite(d):
            continue
        da = (line.angle - a + math.pi / 2) % math.pi - math.pi / 2
        out.append((line.distance - d, da))
    return out


def evaluate_scene(sc: SceneScanner, frames: int, seed: int, step: int = 1, lidar=None, config=None) -> dict:
    """Table 1-3 figures and true-wall errors for one scene at its representative pose."""
    pose = pose_on_route(sc.scenario.route, _representative_s(sc.family, sc.scenario), 0.3, math.radians(1.5))
    rng = np.random.default_rng(seed)
    rows, times, errs = [], [], []
    both = 0
    for _ in range(frames):
        f = sc.frame(pose, rng, lidar)
        r, a = f.ranges[::step], f.angles[::step]
        t = time.perf_counter()
        res = detect(r, a, config=config, rng=rng)
        times.append(time.perf_counter() - t)
        m = res.metrics
        rows.append((m.parallelism, m.heading_fit, m.inlier_share, m.reliability))
        errs += _errors(res, f.truth)
        both += res.left is not None and res.right is not None
    e = np.array(errs) if errs else np.full((1, 2), np.nan)
    mean = np.mean(rows, axis=0)
    return {
        "pose": pose,
        "parallelism": float(mean[0]),
        "heading_fit": float(mean[1]),
        "inlier_share": float(mean[2]),
        "reliability": float(mean[3]),
        "both_edges_rate": both / frames,
        "solve_time_ms": float(np.median(times) * 1e3),
        "distance_rms_cm": float(np.sqrt(np.mean(e[:, 0] ** 2)) * 100),
        "angle_rms_deg": float(math.degrees(np.sqrt(np.mean(e[:, 1] ** 2)))),
    }


def detection_rate(sc: SceneScanner, poses: int, seed: int) -> dict:
    """Over random poses along the route: how often both, one or no edges are found, and correct."""
    rng = np.random.default_rng(seed)
    length = float(np.hypot(*np.diff(sc.scenario.route, axis=0).T).sum())
    counts = {"both": 0, "one": 0, "none": 0}
    correct = found = 0
    for _ in range(poses):
        pose = pose_on_route(
            sc.scenario.route, rng.uniform(0, length), rng.uniform(-0.8, 0.8), math.radians(rng.uniform(-5, 5))
        )
        f = sc.frame(pose, rng)
        res = detect(f.ranges, f.angles, rng=rng)
        n = (res.left is not None) + (res.right is not None)
        counts[["none", "one", "both"][n]] += 1
        for d_err, a_err in _errors(res, f.truth):
            found += 1
            correct += abs(d_err) < 0.2 and abs(a_err) < math.radians(3)
    return {
        "poses": poses,
        "both_rate": counts["both"] / poses,
        "one_rate": counts["one"] / poses,
        "none_rate": counts["none"] / poses,
        "correct_rate": correct / found if found else 0.0,
    }


SWEEP = {
    "range_sigma": [0.0, 0.01, 0.02, 0.05, 0.1],
    "dust_prob": [0.0, 0.05, 0.1, 0.2, 0.3],
    "resolution_deg": [0.25, 0.5, 0.75, 1.0, 1.5],
    "roughness": [0.0, 0.02, 0.05, 0.1, 0.2, 0.3],
}


def sweep(frames: int, seed: int) -> dict:
    """Reliability and true-wall error against range noise, dust, angular step and wall roughness.

    Each value is the mean over the straight, turn and intersection scenes.
    """
    base = [SceneScanner(SCENES[k], SCENE_SEED) for k in "abc"]
    out: dict[str, list] = {name: [] for name in SWEEP}
    for name, values in SWEEP.items():
        for v in values:
            if name == "roughness":
                scanners, lidar = [SceneScanner(SCENES[k], SCENE_SEED, roughness=v) for k in "abc"], None
            else:
                scanners, lidar = base, LidarConfig(**{name: v})
            res = [evaluate_scene(sc, frames, seed, lidar=lidar) for sc in scanners]
            out[name].append(
                {
                    "value": v,
                    "reliability": float(np.mean([r["reliability"] for r in res])),
                    "distance_rms_cm": float(np.mean([r["distance_rms_cm"] for r in res])),
                    "angle_rms_deg": float(np.mean([r["angle_rms_deg"] for r in res])),
                }
            )
    return out


def plot_scene(sc: SceneScanner, path: Path, seed: int) -> None:
    """A figure like the paper's Fig. 3: the scan's regions by colour and the final edges."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pose = pose_on_route(sc.scenario.route, _representative_s(sc.family, sc.scenario), 0.3, math.radians(1.5))
    f = sc.frame(pose, np.random.default_rng(seed))
    res = detect(f.ranges, f.angles, rng=seed)
    pts = res.points
    fig, ax = plt.subplots(figsize=(7, 6))
    ok = np.isfinite(pts[:, 0])
    ax.scatter(pts[ok & (res.labels < 0), 0], pts[ok & (res.labels < 0), 1], s=3, c="0.6", label="break / unassigned")
    cmap = plt.get_cmap("tab20")
    for i, reg in enumerate(res.regions):
        sel = res.labels == i
        kept = reg.status in ("left", "right")
        ax.scatter(pts[sel, 0], pts[sel, 1], s=5 if kept else 3, color=cmap(i % 20), alpha=1.0 if kept else 0.35)
    for line, colour, name in ((res.left, "tab:green", "left edge"), (res.right, "tab:red", "right edge")):
        if line is not None:
            (x0, y0), (x1, y1) = line.start, line.end
            ax.plot(
                [x0, x1],
                [y0, y1],
                color=colour,
                lw=2.5,
                label=f"{name}: {line.distance:.2f} m, {math.degrees(line.angle):.1f} deg",
            )
    ax.plot(0, 0, "k^", ms=9, label="scanner")
    m = res.metrics
    ax.set_title(f"{sc.family}: reliability {100 * m.reliability:.1f} % ({len(res.regions)} regions)")
    ax.set_aspect("equal")
    ax.set_xlim(-8, 21)
    ax.set_ylim(-12, 12)
    ax.set_xlabel("x, sensor frame (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="lower left", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sweep(data: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = {
        "range_sigma": "range noise sigma (m)",
        "dust_prob": "dust probability",
        "resolution_deg": "angular step (deg)",
        "roughness": "wall roughness sigma (m)",
    }
    fig, axs = plt.subplots(2, len(data), figsize=(4 * len(data), 6), sharey="row")
    for col, (name, rows) in enumerate(data.items()):
        x = [r["value"] for r in rows]
        axs[0, col].plot(x, [100 * r["reliability"] for r in rows], "o-")
        axs[1, col].plot(x, [r["distance_rms_cm"] for r in rows], "o-", label="distance RMS (cm)")
        axs[1, col].plot(x, [r["angle_rms_deg"] for r in rows], "s-", label="angle RMS (deg)")
        axs[1, col].set_xlabel(labels[name])
    axs[0, 0].set_ylabel("reliability (%)")
    axs[1, 0].set_ylabel("error against true walls")
    axs[1, 0].legend()
    fig.suptitle("Detector robustness (mean over straight, turn, intersection scenes)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _paper(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise SystemExit(f"error: cannot read the paper's tables from {path}: {exc}") from None


def main(argv: list[str] | None = None, prog: str | None = None) -> dict:
    ap = ArgumentParser(prog=prog or "python -m mine_nav_tools.reproduce", description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=50, help="noise draws per scene (default 50)")
    ap.add_argument(
        "--poses", type=int, default=200, help="random poses per family for the detection rate (default 200)"
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sweep", action="store_true", help="also sweep noise, dust and angular step")
    ap.add_argument("--json", type=Path, help="write every figure to this JSON file")
    ap.add_argument("--plots", type=Path, help="write Fig. 3-like plots to this directory")
    ap.add_argument("--paper", type=Path, default=TABLES, help="the paper's tables as JSON (default: the shipped copy)")
    args = ap.parse_args(argv)
    for name in ("frames", "poses"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} must be >= 1")
    paper = _paper(args.paper)
    t1 = paper["table1_reliability_percent"]
    t2 = paper["table2_solve_time_ms"]
    t3 = paper["table3_reliability_by_angular_step_percent"]

    scanners = {k: SceneScanner(fam, SCENE_SEED) for k, fam in SCENES.items()}
    results: dict = {"scenes": {}, "config": vars(DetectorConfig()) | {}}
    print(
        f"Scenes: seed {SCENE_SEED}, wall roughness {SCENE_ROUGHNESS} m, LMS111 (0.5 deg, 20 m, 12 mm); {args.frames} frames each"
    )
    print("Table 1: reliability (%), ours / paper")
    print(f"{'scene':26s} {'parallelism':>15s} {'heading fit':>15s} {'inlier share':>15s} {'reliability':>15s}")
    means = []
    for key, sc in scanners.items():
        r = evaluate_scene(sc, args.frames, args.seed)
        steps = [evaluate_scene(sc, args.frames, args.seed, step=k)["reliability"] for k in (1, 2, 3)]
        r["reliability_by_step"] = steps
        results["scenes"][sc.family] = r
        ours = [100 * r[k] for k in ("parallelism", "heading_fit", "inlier_share", "reliability")]
        means.append(ours)
        ref = t1.get(key, [math.nan] * 4)
        cells = " ".join(f"{o:6.2f} / {p:6.2f}" for o, p in zip(ours, ref, strict=True))
        print(f"({key}) {sc.family:22s} {cells}")
    mean = np.mean(means, axis=0)
    ref = t1.get("mean", [math.nan] * 4)
    print(f"{'mean':26s} " + " ".join(f"{o:6.2f} / {p:6.2f}" for o, p in zip(mean, ref, strict=True)))

    print("\nTable 2: solve time per scan (ms), ours (median, this machine) / paper (MATLAB)")
    for key, sc in scanners.items():
        print(
            f"({key}) {sc.family:22s} {results['scenes'][sc.family]['solve_time_ms']:8.3f} / {t2.get(key, math.nan):6.2f}"
        )

    print("\nTable 3: reliability (%) at 1x, 2x, 3x the angular step, ours / paper")
    for key, sc in scanners.items():
        ours = [100 * v for v in results["scenes"][sc.family]["reliability_by_step"]]
        ref = t3.get(key, [math.nan] * 3)
        print(f"({key}) {sc.family:22s} " + " ".join(f"{o:6.2f} / {p:6.2f}" for o, p in zip(ours, ref, strict=True)))

    print("\nBeyond the paper: error against the true walls at the scene pose, and detection over random poses")
    print(
        f"{'family':24s} {'dist RMS cm':>11s} {'angle RMS deg':>13s} {'both':>7s} {'one':>7s} {'none':>7s} {'correct':>8s}"
    )
    for sc in scanners.values():
        rate = detection_rate(sc, args.poses, args.seed + 1)
        r = results["scenes"][sc.family]
        r["detection"] = rate
        print(
            f"{sc.family:24s} {r['distance_rms_cm']:11.2f} {r['angle_rms_deg']:13.3f} {100 * rate['both_rate']:6.1f}% "
            f"{100 * rate['one_rate']:6.1f}% {100 * rate['none_rate']:6.1f}% {100 * rate['correct_rate']:7.1f}%"
        )

    if args.sweep:
        data = sweep(max(10, args.frames // 2), args.seed)
        results["sweep"] = data
        for name, rows in data.items():
            print(f"\nSweep over {name}: value, reliability %, distance RMS cm, angle RMS deg")
            for row in rows:
                print(
                    f"  {row['value']:6.3f} {100 * row['reliability']:8.2f} {row['distance_rms_cm']:8.2f} {row['angle_rms_deg']:8.3f}"
                )
        if args.plots:
            args.plots.mkdir(parents=True, exist_ok=True)
            plot_sweep(data, args.plots / "sweep.png")
    if args.plots:
        args.plots.mkdir(parents=True, exist_ok=True)
        for key, sc in scanners.items():
            plot_scene(sc, args.plots / f"fig3_{key}_{sc.family}.png", args.seed)
        print(f"\nplots written to {args.plots}/")
    if args.json:
        results["paper"] = paper
        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_text(args.json, json.dumps(results, indent=1, default=float))
        print(f"figures written to {args.json}")
    return results


if __name__ == "__main__":
    main()
