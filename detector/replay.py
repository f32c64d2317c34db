"""Run the edge detector over a whole recorded laser log and report how it did.

    python -m detector.replay LOG [--format carmen|g2o|rosbag|csv] [--json OUT] [--plot PNG]
        [--video MP4] [--strict] [--design-width MIN MAX] [--expect-open] [--gate sensor|tracked]
        [--openings [--openings-FIELD VALUE ...]]

Reports how many scans had both, one or no edges, the distribution of the paper's metrics,
roadway width statistics and detection speed. When the log has poses, it also measures
world-frame consistency: each detected wall, moved into the world frame with its scan's pose,
is compared with the same side's wall in the following scans (line-to-line distance and angle).
``--expect-open`` marks a log of open halls, where any detected roadway is a false one.
``--openings`` also finds each scan's openings (``find_openings``, its ``OpeningsConfig`` fields as
``--openings-FIELD``), draws their mouths on the map and, with poses, measures how far the same
opening seen from the next scans lies from itself in the world frame.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mine_nav_common.atomic import write_text
from mine_nav_common.cli import ArgumentParser
from mine_nav_common.options import add_config_arguments, config_from_arguments, enum_value

from . import _kernel as K
from .config import DetectorConfig
from .core import detect_batch
from .io import LogData, LogFormatError, iter_batches, read_log
from .openings import Opening, OpeningsConfig, find_openings
from .tracker import EdgeTracker, HeadingGate


@dataclasses.dataclass
class ReplayResult:
    log: LogData
    lines: np.ndarray
    """(N, 2, fields) line records per scan."""
    metrics: np.ndarray
    """(N, 4): parallelism, heading fit, inlier share, reliability."""
    seconds: float
    labels: list[np.ndarray] | None = None
    """Per scan, each beam's region (-1: none), when ``run(keep_labels=True)``; what ``video`` draws."""
    openings: list[tuple[Opening, ...]] | None = None
    """Per scan, its openings (sensor frame), when ``run(openings=...)``."""
    openings_seconds: float = 0.0


def run(
    log: LogData,
    config: DetectorConfig,
    seed: int = 0,
    progress: bool = True,
    gate: HeadingGate | str = HeadingGate.SENSOR,
    keep_labels: bool = False,
    openings: OpeningsConfig | None = None,
) -> ReplayResult:
    """Detect edges in every scan of a log: in batches with the sensor-fixed gate, or scan by scan
    with the tracked one (``detector.EdgeTracker``, continued while the beam angles stay the same).
    ``keep_labels`` keeps each beam's region too (for ``video``); ``openings`` finds each scan's
    openings with that config."""
    gate = enum_value(HeadingGate, gate, "gate")
    rng = np.random.default_rng(seed)
    lines, metrics, labels, found = [], [], [], []
    elapsed = elapsed_openings = 0.0
    tracker: EdgeTracker | None = None
    for batch in tqdm(list(iter_batches(log.scans)), desc="detecting", disable=not progress):
        cfg = dataclasses.replace(config, range_max=min(config.range_max, batch[0].range_max))
        if gate is HeadingGate.SENSOR:
            ranges, angles = np.stack([s.ranges for s in batch]), np.stack([s.angles for s in batch])
            t = time.perf_counter()
            res = detect_batch(ranges, angles, config=cfg, rng=rng)
            elapsed += time.perf_counter() - t
            results = [res[b] for b in range(len(res))]
            lines.append(res.lines)
        else:
            t = time.perf_counter()
            results = []
            for s in batch:
                if (
                    tracker is None
                    or tracker.detector.config != cfg
                    or not np.array_equal(tracker.detector.angles, s.angles)
                ):
                    tracker = EdgeTracker(s.angles, cfg, {"gate": gate})
                results.append(tracker.detect(s.ranges, rng=rng))
            elapsed += time.perf_counter() - t
            lines.append(np.stack([r.lines for r in results]))
        for r in results:
            m = r.metrics
            metrics.append((m.parallelism, m.heading_fit, m.inlier_share, m.reliability))
            if keep_labels:
                labels.append(r.labels.astype(np.int16))
        if openings is not None:
            t = time.perf_counter()
            found += [find_openings(r, openings) for r in results]
            elapsed_openings += time.perf_counter() - t
    empty = np.zeros((0, 2, K.LINE_FIELDS))
    all_lines = np.concatenate(lines) if lines else empty
    return ReplayResult(
        log, all_lines, np.array(metrics).reshape(-1, 4), elapsed, labels if keep_labels else None,
        found if openings is not None else None, elapsed_openings,
    )  # fmt: skip


def _to_world(p: tuple[float, float], pose: tuple[float, float, float]) -> np.ndarray:
    """A sensor-frame point in the world frame."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]]) @ np.asarray(p, dtype=float) + (x, y)


def _world_line(rec: np.ndarray, pose: tuple[float, float, float]) -> tuple[np.ndarray, float, np.ndarray]:
    """(unit normal, offset, midpoint of the extent) of a sensor-frame line in the world frame."""
    p0 = _to_world((rec[K.L_X0], rec[K.L_Y0]), pose)
    p1 = _to_world((rec[K.L_X1], rec[K.L_Y1]), pose)
    d = (p1 - p0) / max(np.linalg.norm(p1 - p0), 1e-12)
    n = np.array([-d[1], d[0]])
    return n, float(n @ p0), 0.5 * (p0 + p1)


def consistency(result: ReplayResult, neighbours: int = 3) -> dict[str, float] | None:
    """Median and p90 of distance (m) and angle (deg) between each wall and the same side's wall
    in the next ``neighbours`` scans, all in the world frame. None when the log has no poses."""
    scans = result.log.scans
    if not scans or any(s.pose is None for s in scans):
        return None
    dists, angs = [], []
    for i in range(len(scans)):
        for side in (0, 1):
            if result.lines[i, side, K.L_VALID] <= 0:
                continue
            ni, _ci, mid = _world_line(result.lines[i, side], scans[i].pose)
            for j in range(i + 1, min(len(scans), i + 1 + neighbours)):
                if result.lines[j, side, K.L_VALID] <= 0:
                    continue
                nj, cj, _ = _world_line(result.lines[j, side], scans[j].pose)
                dists.append(abs(nj @ mid - cj))
                cosang = min(1.0, abs(float(ni @ nj)))
                angs.append(math.degrees(math.acos(cosang)))
    if not dists:
        return {"pairs": 0}
    return {
        "pairs": len(dists),
        "distance_median_m": float(np.median(dists)),
        "distance_p90_m": float(np.percentile(dists, 90)),
        "angle_median_deg": float(np.median(angs)),
        "angle_p90_deg": float(np.percentile(angs, 90)),
    }


def opening_consistency(result: ReplayResult, neighbours: int = 3, gate: float = 1.5) -> dict[str, float] | None:
    """How far each opening whose mouth was seen whole (``bounded``) lies from itself in the next
    ``neighbours`` scans, world frame: for each such opening and each later scan, the distance to
    that scan's nearest bounded opening centre, when within ``gate`` m (else it was not seen
    again there). Median and p90 of those distances, m, and the share of looks that found it.
    None without openings or poses."""
    scans = result.log.scans
    if result.openings is None or not scans or any(s.pose is None for s in scans):
        return None
    centres = [
        np.array([_to_world(o.centre, s.pose) for o in ops if o.bounded]).reshape(-1, 2)
        for ops, s in zip(result.openings, scans, strict=True)
    ]
    dists, looks = [], 0
    for i, here in enumerate(centres):
        for j in range(i + 1, min(len(scans), i + 1 + neighbours)):
            if not len(centres[j]):
                looks += len(here)
                continue
            for c in here:
                looks += 1
                d = float(np.min(np.hypot(*(centres[j] - c).T)))
                if d <= gate:
                    dists.append(d)
    if not dists:
        return {"pairs": 0, "looks": looks}
    return {
        "pairs": len(dists),
        "looks": looks,
        "seen_again_share": len(dists) / looks,
        "distance_median_m": float(np.median(dists)),
        "distance_p90_m": float(np.percentile(dists, 90)),
    }


def summarise(result: ReplayResult, expect_open: bool = False) -> dict:
    lines = result.lines
    n = len(lines)
    valid = lines[:, :, K.L_VALID] > 0 if n else np.zeros((0, 2), bool)
    both = valid.all(axis=1)
    none = ~valid.any(axis=1)
    width = lines[both, 0, K.L_DIST] + lines[both, 1, K.L_DIST] if n else np.zeros(0)
    found = ~none
    names = ("parallelism", "heading_fit", "inlier_share", "reliability")
    dist = {}
    for k, name in enumerate(names):
        v = result.metrics[found, k] if n else np.zeros(0)
        dist[name] = (
            {q: float(np.percentile(v, p)) for q, p in (("p10", 10), ("median", 50), ("p90", 90))} if len(v) else {}
        )
        if len(v):
            dist[name]["mean"] = float(v.mean())
    out = {
        "log": str(result.log.path),
        "format": result.log.format.value,
        "scans": n,
        "skipped_lines": result.log.skipped,
        "skipped_by_reason": result.log.skipped_by_reason,
        "invalid_beams": result.log.invalid_beams,
        "both_edges": int(both.sum()),
        "one_edge": int((found & ~both).sum()),
        "no_edges": int(none.sum()),
        "metrics_of_scans_with_edges": dist,
        "width_m": {
            "mean": float(width.mean()),
            "median": float(np.median(width)),
            "p10": float(np.percentile(width, 10)),
            "p90": float(np.percentile(width, 90)),
        }
        if len(width)
        else {},
        "scans_per_second": n / result.seconds if result.seconds > 0 else math.inf,
        "world_consistency": consistency(result),
    }
    if expect_open:
        out["false_roadway_rate"] = float(both.mean()) if n else 0.0
    if result.openings is not None:
        counts = np.array([len(o) for o in result.openings])
        out["openings"] = {
            "scans_with_openings": int((counts > 0).sum()),
            "per_scan_mean": float(counts.mean()) if n else 0.0,
            "bounded_share": float(np.mean([o.bounded for ops in result.openings for o in ops]))
            if counts.sum()
            else 0.0,
            "scans_per_second": n / result.openings_seconds if result.openings_seconds > 0 else math.inf,
            "world_consistency": opening_consistency(result),
        }
    return out


def plot(result: ReplayResult, path: Path, every: int = 1) -> None:
    """Map of the scans in the world frame with detected edges, and histograms of the metrics."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scans = result.log.scans
    has_pose = scans and all(s.pose is not None for s in scans)
    fig = plt.figure(figsize=(14, 7))
    ax = fig.add_subplot(1, 2, 1)
    if has_pose:
        pts, segs = [], {0: [], 1: []}
        for i in range(0, len(scans), every):
            s = scans[i]
            x, y, th = s.pose
            ok = np.isfinite(s.ranges) & (s.ranges < s.range_max)
            a = s.angles[ok] + th
            pts.append(np.column_stack([x + s.ranges[ok] * np.cos(a), y + s.ranges[ok] * np.sin(a)])[::3])
            for side in (0, 1):
                rec = result.lines[i, side]
                if rec[K.L_VALID] > 0:
                    ends = ((rec[K.L_X0], rec[K.L_Y0]), (rec[K.L_X1], rec[K.L_Y1]))
                    segs[side].append(np.array([_to_world(p, s.pose) for p in ends]))
        allp = np.concatenate(pts)
        ax.scatter(allp[:, 0], allp[:, 1], s=0.2, c="0.6", label="scan points")
        from matplotlib.collections import LineCollection

        ax.add_collection(LineCollection(segs[0], colors="tab:green", linewidths=0.6, label="left edges"))
        ax.add_collection(LineCollection(segs[1], colors="tab:red", linewidths=0.6, label="right edges"))
        if result.openings is not None:
            mouths = [
                np.array([_to_world(o.start, scans[i].pose), _to_world(o.end, scans[i].pose)])
                for i in range(0, len(scans), every)
                for o in result.openings[i]
                if o.bounded
            ]
            ax.add_collection(
                LineCollection(
                    mouths, colors="tab:purple", linewidths=2.0, alpha=0.6, label="openings (mouths seen whole)"
                )
            )
        ax.plot([s.pose[0] for s in scans], [s.pose[1] for s in scans], "k-", lw=0.5, label="trajectory")
        ax.set_aspect("equal")
        ax.legend(loc="upper right", fontsize=8, markerscale=10)
        ax.set_title(f"{result.log.path.name}: {len(scans)} scans, detected edges in the world frame")
    else:
        ax.text(0.5, 0.5, "log has no poses: no map", ha="center", transform=ax.transAxes)
    found = result.lines[:, :, K.L_VALID].max(axis=1) > 0
    for k, name in enumerate(("parallelism", "heading fit", "inlier share", "reliability")):
        h = fig.add_subplot(4, 2, 2 * k + 2)
        h.hist(100 * result.metrics[found, k], bins=40, color="tab:blue")
        h.set_xlabel(f"{name} (%)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def video(result: ReplayResult, path: Path, fps: int = 20, limit: int | None = None) -> None:
    """Per-scan animation of what ``run`` computed (with ``keep_labels``): the points coloured by
    region and the edges it found, so the frames agree with the summary (needs imageio-ffmpeg)."""
    import imageio.v2 as imageio
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .core import WallLine

    if result.labels is None:
        raise ValueError("video: the replay kept no region labels; run(..., keep_labels=True)")
    scans = result.log.scans[:limit] if limit else result.log.scans
    fig, ax = plt.subplots(figsize=(6, 6))
    path.parent.mkdir(parents=True, exist_ok=True)
    reach = min(max((s.range_max for s in scans), default=20.0), 25.0)
    with imageio.get_writer(path, fps=fps, codec="libx264", quality=6, macro_block_size=1) as writer:
        for i, s in enumerate(tqdm(scans, desc="video")):
            labels = result.labels[i]
            ax.clear()
            with np.errstate(invalid="ignore"):
                pts = np.column_stack([s.ranges * np.cos(s.angles), s.ranges * np.sin(s.angles)])
            ax.scatter(
                pts[:, 0], pts[:, 1], s=3, c=np.where(labels >= 0, labels % 10, -1), cmap="tab10", vmin=-1, vmax=9
            )
            for rec, colour in zip(result.lines[i], ("tab:green", "tab:red"), strict=True):
                line = WallLine._from_record(rec)
                if line is not None:
                    ax.plot([line.start[0], line.end[0]], [line.start[1], line.end[1]], color=colour, lw=3)
            ax.plot(0, 0, "k^")
            ax.set_xlim(-reach, reach)
            ax.set_ylim(-reach, reach)
            ax.set_aspect("equal")
            ax.set_title(f"scan {i}: reliability {100 * result.metrics[i, 3]:.1f} %")
            fig.canvas.draw()
            writer.append_data(np.asarray(fig.canvas.buffer_rgba())[..., :3])
    plt.close(fig)


def main(argv: list[str] | None = None, prog: str | None = None) -> dict:
    ap = ArgumentParser(prog=prog or "python -m detector.replay", description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "log", type=Path, help="the log file: CARMEN, g2o, a ROS 1 bag or ROS 2 bag folder, CSV (.gz, .zip)"
    )
    ap.add_argument("--format", choices=["carmen", "g2o", "rosbag", "csv"], help="the log's format (default: inferred)")
    ap.add_argument("--topic", help="ROS bags: the LaserScan topic (default: all)")
    ap.add_argument("--strict", action="store_true", help="stop at the first corrupt line")
    ap.add_argument(
        "--design-width", nargs=2, type=float, metavar=("MIN", "MAX"), help="roadway design width bounds, m"
    )
    ap.add_argument(
        "--expect-open", action="store_true", help="the log shows open halls: report the false-roadway rate"
    )
    ap.add_argument("--json", type=Path, help="write the summary (and the records skipped) here")
    ap.add_argument("--plot", type=Path, help="draw the detected edges in the world frame (the log's poses) here")
    ap.add_argument("--video", type=Path, help="write an animation of the scans and their edges here (.gif, .mp4)")
    ap.add_argument("--video-scans", type=int, help="only the first N scans in the video")
    ap.add_argument("--seed", type=int, default=0, help="RANSAC's seed")
    ap.add_argument(
        "--gate",
        choices=[g.value for g in HeadingGate],
        default="sensor",
        help="lines must agree with the sensor's heading (the paper) or with the road tracked from the previous scan",
    )
    ap.add_argument("--openings", action="store_true", help="also find each scan's openings (find_openings)")
    add_config_arguments(ap, OpeningsConfig, "openings")
    args = ap.parse_args(argv)
    try:
        openings = config_from_arguments(args, OpeningsConfig, "openings") if args.openings else None
    except ValueError as exc:
        ap.error(str(exc))
    config = DetectorConfig(range_max=1e6)
    if args.design_width:
        config = dataclasses.replace(
            config, design_width_min=args.design_width[0], design_width_max=args.design_width[1]
        )
    try:
        log = read_log(args.log, args.format, strict=args.strict, topic=args.topic)
    except LogFormatError as exc:
        ap.exit(2, f"error: {exc}\n")
    if log.skipped or log.invalid_beams:
        reasons = "; ".join(f"{n} {why}" for why, n in log.skipped_by_reason.items())
        print(
            f"{log.path}: {log.skipped} records skipped ({reasons or 'none'}); {log.invalid_beams} beams not a range, read as no return"
        )
    if not log.scans:
        ap.exit(2, f"error: {log.path}: no scan could be read ({log.skipped} records skipped)\n")
    result = run(log, config, args.seed, gate=args.gate, keep_labels=args.video is not None, openings=openings)
    summary = summarise(result, args.expect_open) | {"gate": args.gate}
    print(
        f"{summary['log']} ({summary['format']}): {summary['scans']} scans, {summary['skipped_lines']} records skipped, {args.gate} gate"
    )
    n = max(summary["scans"], 1)
    print(
        f"  both edges {summary['both_edges']} ({100 * summary['both_edges'] / n:.1f} %), one {summary['one_edge']} ({100 * summary['one_edge'] / n:.1f} %), none {summary['no_edges']} ({100 * summary['no_edges'] / n:.1f} %)"
    )
    for name, d in summary["metrics_of_scans_with_edges"].items():
        if d:
            print(
                f"  {name:13s} mean {100 * d['mean']:6.2f} %  median {100 * d['median']:6.2f} %  p10 {100 * d['p10']:6.2f} %"
            )
    if summary["width_m"]:
        w = summary["width_m"]
        print(f"  roadway width: median {w['median']:.2f} m (p10 {w['p10']:.2f}, p90 {w['p90']:.2f})")
    print(f"  detection speed: {summary['scans_per_second']:.0f} scans/s")
    c = summary["world_consistency"]
    if c and c.get("pairs"):
        print(
            f"  world-frame consistency over {c['pairs']} wall pairs: distance median {100 * c['distance_median_m']:.1f} cm, p90 {100 * c['distance_p90_m']:.1f} cm; angle median {c['angle_median_deg']:.2f} deg, p90 {c['angle_p90_deg']:.2f} deg"
        )
    if args.expect_open:
        print(f"  false-roadway rate (open halls): {100 * summary['false_roadway_rate']:.1f} %")
    if "openings" in summary:
        o = summary["openings"]
        print(
            f"  openings: {o['per_scan_mean']:.2f} per scan, in {o['scans_with_openings']} scans,"
            f" {100 * o['bounded_share']:.0f} % seen whole; {o['scans_per_second']:.0f} scans/s"
        )
        oc = o["world_consistency"]
        if oc and oc.get("pairs"):
            print(
                f"  the same opening from the next scans, world frame: {100 * oc['distance_median_m']:.1f} cm median,"
                f" {100 * oc['distance_p90_m']:.1f} cm p90 over {oc['pairs']} pairs ({100 * oc['seen_again_share']:.0f} % of looks)"
            )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        extra = {"openings_config": dataclasses.asdict(openings)} if openings else {}
        write_text(args.json, json.dumps(summary | extra | {"problems": log.problems[:100]}, indent=1))
    if args.plot:
        plot(result, args.plot)
    if args.video:
        video(result, args.video, limit=args.video_scans)
    return summary


if __name__ == "__main__":
    main()
