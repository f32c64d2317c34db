"""Judge the openings detector (``detector.find_openings``) against the roadway generator's truth.

    python -m mine_nav_tools.openings [--poses 200] [--seed 0] [--json PATH] [--plots DIR]
                                      [--env-version N] [--openings-FIELD VALUE ...]
                                      [--history M] [--tracking-FIELD VALUE ...] [--workers N]

Junction families: ``--poses`` random sensor poses per family, each on a new roadway, on the route
from 18 m before a junction's centre to 3 m past it (lateral +-0.8 m, yaw +-5 deg, LMS111 noise).
Every branch mouth within 15 m of the sensor, at least 1 m wider than the loader, in the lidar's
line of sight, and not yet entered (the sensor at least 0.5 m on the drift's side of the mouth's
line) is judged (the detection rate is also given for the mouths within 10 m, and for those
whose both ends lie in the field of view). It is detected when a reported opening whose mouth
runs within 45 deg of the true mouth's line (the drift's wall line: an opening across the drift,
as the drift going on beyond a crossing, is another gap) has its centre within max(1.5 m, a
quarter of the mouth's width) of the true centre. A mined-out junction's gap in the wall line is
up to 12.8 m long, and the finder often reports the branch's own entrance instead: also counted
(``detected_or_entrance_rate``) is a miss where a reported opening lies across the branch, its
mouth crossing the true branch axis within ``ENTRANCE`` m of the drift's wall line and running
within 45 deg of square to that axis. Then come the centre's distance from the true
one, the bearing error of the centre (also for the mouths at least 5 m away) and, when the branch
walls are in view (``Opening.axis_from_walls``), the axis error and the distance of
``Opening.axis_crossing`` from where the true branch axis crosses the drift's wall line.

Plain drifts (straight and turn families, and straight drifts with 0.2 m rough walls):
``--poses`` random poses each; a scan has a false opening when the space just beyond a reported
mouth is rock (fewer than three of five points 1 m beyond the mouth's line lie in the roadway):
a curve's continuation ahead is not false; a gap reported in a solid wall is.

The finder's settings are ``OpeningsConfig``'s, each as ``--openings-FIELD``; ``--env-version N``
starts from ``MineNav-vN``'s (``mine_nav_env.config.VERSIONS``) instead of the detector's defaults.

``--history M`` judges scan sequences instead: before each pose, the scans every ``STEP`` m along
the last M m of the route (the same lateral and yaw offsets) go through an ``OpeningTracker``
(``--tracking-FIELD``) with odometry from pose to pose, noisy by ``ODOMETRY_NOISE``, and what it
reports at the pose is judged, the false openings of the plain drifts too. ``this scan`` gives the
detection rate of the pose's own scan on the same poses. The sequences draw their noise from a
generator of their own, so every ``--history`` and tracker setting is judged on the same poses.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np
from shapely import contains_xy
from shapely.geometry import Polygon

from detector import EdgeResult, Opening, OpeningsConfig, OpeningTracker, OpeningTrackingConfig, detect, find_openings
from mine_nav_common.angles import wrap_angle
from mine_nav_common.atomic import write_text
from mine_nav_common.cli import ArgumentParser
from mine_nav_common.options import add_config_arguments, config_from_arguments
from mine_nav_common.parallel import default_workers, run_tasks
from mine_nav_env import Scenario, generate
from mine_nav_env.config import VERSIONS, roadway_config
from mine_nav_env.sim.geometry import pose_on_route, segments_intersect
from mine_nav_env.sim.lidar import LidarConfig, scan
from mine_nav_env.sim.vehicle import VehicleConfig

JUNCTION_FAMILIES = ("intersection", "multi_intersection", "irregular_intersection")
ROADWAYS_VERSION = 3
"""The judge lays the roadways of this env version: the finder's settings were chosen on them
(``MineNav-v4``'s more varied junctions are not judged yet)."""
PLAIN = {"straight": {}, "turn": {}, "straight, rough 0.2 m": {"roughness": 0.2}}
JUDGED_WITHIN = 15.0  # m from the sensor
NEAR = 10.0  # m: the detection rate is also given for the mouths this close
LINE_WITHIN_DEG = 45.0  # an opening whose mouth runs farther off the true mouth's line is another gap
ABEAM = 5.0  # m: the bearing error is also given for the mouths at least this far (closer, a
# metre along a 12 m mouth beside the sensor turns its centre's bearing by tens of degrees)
MIN_BRANCH = VehicleConfig().width + 1.0  # m: branches at least 1 m wider than the loader
ENTRANCE = (-1.0, 8.0)  # m along the branch axis from the drift's wall line: where an opening across it counts
STEP = 0.25  # m between the scans of an approach (2.5 m/s at 10 Hz)
# odometry's sigma per metre moved: of each axis's translation (m), of the heading (rad)
ODOMETRY_NOISE = (0.02, math.radians(0.4))


def line_angle(o: Opening, direction: float) -> float:
    """The angle between an opening's mouth line and a direction, as lines (0 to pi/2), rad."""
    return abs(wrap_angle(2.0 * (o.direction - direction))) / 2.0


def _rms_deg(errors: list[float]) -> float:
    return math.degrees(float(np.sqrt(np.mean(np.square(errors))))) if errors else math.nan


def _to_sensor(pose: tuple[float, float, float], xy: tuple[float, float]) -> np.ndarray:
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    dx, dy = xy[0] - x, xy[1] - y
    return np.array([c * dx + s * dy, -s * dx + c * dy])


def _entered(mouth, junction, pose: tuple[float, float, float]) -> bool:
    """Is the sensor less than 0.5 m on the drift's side of the mouth's line (in it or beyond)?"""
    c, s = math.cos(junction.heading), math.sin(junction.heading)
    inward = (
        -1.0 if (-s * (mouth.centre[0] - junction.centre[0]) + c * (mouth.centre[1] - junction.centre[1])) > 0 else 1.0
    )
    depth = inward * (-s * (pose[0] - mouth.centre[0]) + c * (pose[1] - mouth.centre[1]))
    return depth < 0.5


def _in_view(p: np.ndarray, lidar: LidarConfig) -> bool:
    """Does the point (sensor frame) lie inside the lidar's field of view?"""
    return abs(math.atan2(p[1], p[0])) <= math.radians(lidar.fov_deg / 2)


def _whole_in_view(mouth, junction, pose: tuple[float, float, float], lidar: LidarConfig) -> bool:
    """Do both ends of the mouth (along the drift's wall line) lie inside the field of view?"""
    c, s = math.cos(junction.heading), math.sin(junction.heading)
    ends = [(mouth.centre[0] + f * c, mouth.centre[1] + f * s) for f in (-0.5 * mouth.width, 0.5 * mouth.width)]
    return all(_in_view(_to_sensor(pose, e), lidar) for e in ends)


def _axis_on_wall(junction, branch) -> tuple[float, float]:
    """Where the branch's axis crosses the drift's wall line on its side (world frame)."""
    return junction.point(branch.crossing(junction.width), branch.side * 0.5 * junction.width)


def across_entrance(o: Opening, on_wall: np.ndarray, axis: float) -> bool:
    """Does the opening's mouth cross the branch axis (sensor frame, through ``on_wall`` on the
    drift's wall line, pointing ``axis``) within ``ENTRANCE`` of the wall line, within 45 deg of
    square to it?"""
    u = np.array([math.cos(axis), math.sin(axis)])
    stretch = np.concatenate([on_wall + ENTRANCE[0] * u, on_wall + ENTRANCE[1] * u])[None]
    square = line_angle(o, axis) >= math.radians(90.0 - LINE_WITHIN_DEG)
    return square and bool(segments_intersect(stretch, np.array([[*o.start, *o.end]])).any())


def _area(scenario: Scenario) -> Polygon:
    rings = sorted(scenario.walls, key=lambda w: -Polygon(w).area)
    return Polygon(rings[0], rings[1:])


def _false(o: Opening, pose: tuple[float, float, float], area: Polygon) -> bool:
    """Is the space beyond the mouth rock? Five points 1 m beyond the mouth's line (away from the
    sensor), spread along it: false when fewer than three lie inside the roadway."""
    (ax, ay), (bx, by) = o.start, o.end
    length = math.hypot(bx - ax, by - ay)
    nx, ny = -(by - ay) / length, (bx - ax) / length
    if nx * (0.5 * (ax + bx)) + ny * (0.5 * (ay + by)) < 0:  # point away from the sensor
        nx, ny = -nx, -ny
    f = np.linspace(0.1, 0.9, 5)
    px, py = ax + f * (bx - ax) + nx, ay + f * (by - ay) + ny
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    return int(contains_xy(area, x + c * px - s * py, y + s * px + c * py).sum()) < 3


def _scan(
    segs: np.ndarray, pose, lidar: LidarConfig, rng, config: OpeningsConfig
) -> tuple[EdgeResult, tuple[Opening, ...]]:
    """The detector's result and openings for a noisy scan of ``segs`` from ``pose``."""
    ranges = scan(segs, pose, lidar, rng)
    result = detect(ranges, lidar.angles, rng=rng)
    return result, find_openings(result, config)


def _generators(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The judge's generators for one family: the roadways, poses and single scans; and the scan
    sequences' scans and odometry, apart so that every ``history`` is judged on the same poses."""
    return np.random.default_rng(seed), np.random.default_rng([seed, 1])


def _offsets(rng: np.random.Generator) -> tuple[float, float]:
    """A judged pose's offsets from the route: lateral (m, +-0.8) and yaw (rad, +-5 deg)."""
    return rng.uniform(-0.8, 0.8), math.radians(rng.uniform(-5, 5))


def odometry(prev: tuple[float, float, float], pose: tuple[float, float, float], rng) -> tuple[float, float, float]:
    """``pose`` in ``prev``'s frame (dx, dy, dtheta), with ``ODOMETRY_NOISE``."""
    dx, dy = _to_sensor(prev, pose[:2])
    moved = math.hypot(dx, dy)
    sigma_xy, sigma_th = ODOMETRY_NOISE
    return (
        float(dx + rng.normal(0.0, sigma_xy * moved)),
        float(dy + rng.normal(0.0, sigma_xy * moved)),
        wrap_angle(pose[2] - prev[2]) + float(rng.normal(0.0, sigma_th * moved)),
    )


def _approach(
    segs: np.ndarray,
    route: np.ndarray,
    s: float,
    offsets: tuple[float, float],
    lidar: LidarConfig,
    rng,
    config: OpeningsConfig,
    tracking: OpeningTrackingConfig,
    history: float,
) -> tuple[tuple[float, float, float], EdgeResult, tuple[Opening, ...], tuple[Opening, ...]]:
    """The scan ``s`` m along the route (``offsets``: lateral m, yaw rad) after an ``OpeningTracker``
    has seen the scans every ``STEP`` m along the ``history`` m before it, with noisy odometry:
    (its pose, its result, its own openings, the tracker's)."""
    tracker = OpeningTracker(tracking)
    prev = None
    for k in range(round(history / STEP), -1, -1):
        pose = pose_on_route(route, max(s - k * STEP, 0.0), *offsets)
        result, openings = _scan(segs, pose, lidar, rng, config)
        tracked = tracker.update(openings, (0.0, 0.0, 0.0) if prev is None else odometry(prev, pose, rng))
        prev = pose
    return pose, result, openings, tracked


def _openings_at(
    segs: np.ndarray,
    route: np.ndarray,
    s: float,
    offsets: tuple[float, float],
    lidar: LidarConfig,
    rngs: tuple[np.random.Generator, np.random.Generator],
    config: OpeningsConfig,
    tracking: OpeningTrackingConfig | None,
    history: float,
) -> tuple[tuple[float, float, float], EdgeResult, tuple[Opening, ...], tuple[Opening, ...]]:
    """(pose, result, its own openings, the openings judged) at the pose ``s`` m along the route:
    one scan's, drawing on ``rngs[0]``, or with ``history`` > 0 the tracker's after the approach
    (``_approach``), drawing on ``rngs[1]``."""
    if history > 0.0:
        return _approach(segs, route, s, offsets, lidar, rngs[1], config, tracking or OpeningTrackingConfig(), history)
    pose = pose_on_route(route, s, *offsets)
    result, openings = _scan(segs, pose, lidar, rngs[0], config)
    return pose, result, openings, openings


def _match(openings, centre: np.ndarray, along: float, width: float) -> Opening | None:
    """The reported opening that is this mouth's (``centre``, sensor frame; its line ``along``), or None."""
    same_line = [o for o in openings if line_angle(o, along) <= math.radians(LINE_WITHIN_DEG)]
    best = min(same_line, key=lambda o: math.dist(o.centre, centre), default=None)
    return None if best is None or math.dist(best.centre, centre) > max(1.5, 0.25 * width) else best


def judge_junctions(
    family: str,
    poses: int,
    seed: int,
    lidar: LidarConfig,
    config: OpeningsConfig,
    tracking: OpeningTrackingConfig | None = None,
    history: float = 0.0,
) -> dict:
    """Detection rate, bearing and axis errors of the branch mouths near random poses; with
    ``history`` > 0, of the openings an ``OpeningTracker`` (``tracking``) reports there after the
    approach (``detected_this_scan_rate``: the last scan's own openings on the same poses)."""
    rng, noise = _generators(seed)
    judged = detected = judged_near = detected_near = judged_whole = detected_whole = entrances = 0
    detected_alone = 0
    bearing_err, axis_err, crossing_err, false_scans, with_walls = [], [], [], 0, 0
    bearing_far, centre_err = [], []
    example = None
    for _ in range(poses):
        scenario = generate(family, rng, roadway_config(ROADWAYS_VERSION))
        junction = scenario.junctions[int(rng.integers(len(scenario.junctions)))]
        s = junction.s + float(rng.uniform(-18.0, 3.0))
        offsets = _offsets(rng)
        segs, nominal = scenario.wall_segments(), scenario.wall_segments(rough=False)
        pose, result, alone, openings = _openings_at(
            segs, scenario.route, s, offsets, lidar, (rng, noise), config, tracking, history
        )
        area = _area(scenario)
        false_scans += any(_false(o, pose, area) for o in openings)
        junction_of = {m: j for j in scenario.junctions for m in j.mouths()}
        branch_of = {m: b for j in scenario.junctions for m, b in zip(j.mouths(), j.branches, strict=True)}
        for mouth in scenario.mouths():
            centre = _to_sensor(pose, mouth.centre)
            r = float(np.hypot(*centre))
            bearing = math.atan2(centre[1], centre[0])
            if r > JUDGED_WITHIN or r < 1.0 or mouth.branch_width < MIN_BRANCH:
                continue
            if not _in_view(centre, lidar) or _entered(mouth, junction_of[mouth], pose):
                continue
            sight = np.array([[pose[0], pose[1], *mouth.centre]])
            # the line of sight to the mouth's centre, stopped 0.3 m short of it
            sight[0, 2:] = sight[0, :2] + (1.0 - 0.3 / r) * (sight[0, 2:] - sight[0, :2])
            if segments_intersect(sight, nominal).any():
                continue
            judged += 1
            judged_near += r <= NEAR
            whole = _whole_in_view(mouth, junction_of[mouth], pose, lidar)
            judged_whole += whole
            along = wrap_angle(junction_of[mouth].heading - pose[2])  # the mouth's line, sensor frame
            axis = wrap_angle(mouth.axis - pose[2])  # the branch's, sensor frame
            on_wall = _to_sensor(pose, _axis_on_wall(junction_of[mouth], branch_of[mouth]))
            detected_alone += _match(alone, centre, along, mouth.width) is not None
            best = _match(openings, centre, along, mouth.width)
            if best is None:
                entrances += any(across_entrance(o, on_wall, axis) for o in openings)
                continue
            detected += 1
            detected_near += r <= NEAR
            detected_whole += whole
            bearing_err.append(wrap_angle(best.bearing - bearing))
            if r >= ABEAM:
                bearing_far.append(bearing_err[-1])
            centre_err.append(math.dist(best.centre, centre))
            if best.axis_from_walls:
                with_walls += 1
                axis_err.append(wrap_angle(best.axis - axis))
                crossing_err.append(math.dist(best.axis_crossing, on_wall))
        remembered = tuple(o for o in openings if o not in alone)
        if (example is None or (remembered and not example[4])) and openings:
            example = (scenario, pose, result, openings, remembered)  # one with a remembered opening, if any
    out = {
        "poses": poses,
        "branches_judged": judged,
        "detected_rate": detected / judged if judged else math.nan,
        "detected_within_10m_rate": detected_near / judged_near if judged_near else math.nan,
        "detected_whole_in_view_rate": detected_whole / judged_whole if judged_whole else math.nan,
        "detected_or_entrance_rate": (detected + entrances) / judged if judged else math.nan,
        "bearing_rms_deg": _rms_deg(bearing_err),
        "bearing_rms_from_5m_deg": _rms_deg(bearing_far),
        "centre_error_median_m": float(np.median(centre_err)) if centre_err else math.nan,
        "axis_from_walls_rate": with_walls / detected if detected else math.nan,
        "axis_rms_deg": _rms_deg(axis_err),
        "axis_median_deg": math.degrees(float(np.median(np.abs(axis_err)))) if axis_err else math.nan,
        "centre_line_median_m": float(np.median(crossing_err)) if crossing_err else math.nan,
        "false_opening_scan_rate": false_scans / poses,
        "_example": example,
    }
    if history > 0.0:
        out["detected_this_scan_rate"] = detected_alone / judged if judged else math.nan
    return out


def judge_plain(
    name: str,
    roadway: dict,
    poses: int,
    seed: int,
    lidar: LidarConfig,
    config: OpeningsConfig,
    tracking: OpeningTrackingConfig | None = None,
    history: float = 0.0,
) -> dict:
    """Share of scans with a false opening at random poses in a plain drift (with ``history`` > 0:
    among the tracker's openings after the approach, as ``judge_junctions``)."""
    rng, noise = _generators(seed)
    family = name.split(",")[0]
    false_scans, example = 0, None
    for _ in range(poses):
        scenario = generate(family, rng, roadway_config(ROADWAYS_VERSION, **roadway))
        length = float(np.hypot(*np.diff(scenario.route, axis=0).T).sum())
        s, offsets = rng.uniform(0, length), _offsets(rng)
        pose, result, _, openings = _openings_at(
            scenario.wall_segments(), scenario.route, s, offsets, lidar, (rng, noise), config, tracking, history
        )
        area = _area(scenario)
        bad = [o for o in openings if _false(o, pose, area)]
        false_scans += bool(bad)
        if bad and example is None:
            example = (scenario, pose, result, openings, ())
    return {"poses": poses, "false_opening_scan_rate": false_scans / poses, "_example": example}


def judge_all(
    poses: int,
    seed: int,
    lidar: LidarConfig,
    config: OpeningsConfig,
    tracking: OpeningTrackingConfig | None = None,
    history: float = 0.0,
    workers: int = 1,
) -> tuple[dict, dict]:
    """Every junction family's and plain drift's figures (``judge_junctions``, ``judge_plain``),
    each family on its own seed: ``seed`` + its index, plus 10 for the plain drifts; the families
    spread over ``workers`` processes (the figures do not depend on it)."""
    tasks = [(f, None, seed + k) for k, f in enumerate(JUNCTION_FAMILIES)]
    tasks += [(n, rd, seed + 10 + k) for k, (n, rd) in enumerate(PLAIN.items())]

    def judge(task: tuple[str, dict | None, int]) -> dict:
        name, roadway, task_seed = task
        if roadway is None:
            return judge_junctions(name, poses, task_seed, lidar, config, tracking, history)
        return judge_plain(name, roadway, poses, task_seed, lidar, config, tracking, history)

    done = run_tasks(judge, tasks, workers, lambda task: f"{task[0]} (seed {task[2]})")
    figures = {name: r for (name, _, _), r in zip(tasks, done, strict=True)}
    return {f: figures[f] for f in JUNCTION_FAMILIES}, {n: figures[n] for n in PLAIN}


def plot_example(name: str, example: tuple, path: Path) -> None:
    from detector.openings import plot_openings

    _, _, result, openings, remembered = example
    plot_openings(result, openings, path, title=name, remembered=remembered)


def main(argv: list[str] | None = None, prog: str | None = None) -> dict:
    ap = ArgumentParser(prog=prog or "python -m mine_nav_tools.openings", description=__doc__.split("\n\n")[0])
    ap.add_argument("--poses", type=int, default=200, help="random poses per family (default 200)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, help="write the figures to this JSON file")
    ap.add_argument("--plots", type=Path, help="write an example scan with its openings per family here")
    ap.add_argument(
        "--env-version",
        type=int,
        choices=sorted(VERSIONS),
        help="start from this env version's openings settings (default: the detector's defaults)",
    )
    ap.add_argument(
        "--history",
        type=float,
        default=0.0,
        help="judge what an OpeningTracker reports after the scans every 0.25 m along this many metres"
        " of approach, with noisy odometry (default 0: each scan alone)",
    )
    ap.add_argument("--workers", type=int, default=default_workers(), help="processes the families are spread over")
    add_config_arguments(ap, OpeningsConfig, "openings")
    add_config_arguments(ap, OpeningTrackingConfig, "tracking")
    args = ap.parse_args(argv)
    if args.poses < 1 or args.workers < 1:
        ap.error("--poses and --workers must be >= 1")
    if not (math.isfinite(args.history) and args.history >= 0.0):
        ap.error(f"--history must be a finite number >= 0, got {args.history}")
    try:
        config = config_from_arguments(
            args,
            OpeningsConfig,
            "openings",
            None if args.env_version is None else VERSIONS[args.env_version]["openings"],
        )
        tracking = config_from_arguments(args, OpeningTrackingConfig, "tracking")
    except ValueError as exc:
        ap.error(str(exc))
    lidar = LidarConfig()
    out: dict = {"config": asdict(config), "junctions": {}, "plain": {}}
    if args.history > 0.0:
        out.update(history_m=args.history, tracking=asdict(tracking))
        print(f"Tracked over the last {args.history:g} m of approach (OpeningTracker, noisy odometry)")
    print(f"Branch mouths within {JUDGED_WITHIN:g} m, at least {MIN_BRANCH:.1f} m wide, in line of sight")
    print(
        f"{'family':24s} {'branches':>8s} {'detected':>9s} {'<=10 m':>7s} {'bearing RMS':>12s} {'>=5 m':>9s}"
        f" {'centre':>7s} {'axis RMS':>9s} {'walls':>6s} {'false':>6s} {'centre line':>12s} {'or entrance':>12s}"
        + (f" {'this scan':>10s}" if args.history > 0.0 else "")
    )
    junctions, plain = judge_all(args.poses, args.seed, lidar, config, tracking, args.history, args.workers)
    for family, r in junctions.items():
        ex = r.pop("_example")
        out["junctions"][family] = r
        print(
            f"{family:24s} {r['branches_judged']:8d} {100 * r['detected_rate']:8.1f}%"
            f" {100 * r['detected_within_10m_rate']:6.1f}% {r['bearing_rms_deg']:10.2f} deg"
            f" {r['bearing_rms_from_5m_deg']:5.2f} deg {r['centre_error_median_m']:5.2f} m"
            f" {r['axis_rms_deg']:5.2f} deg {100 * r['axis_from_walls_rate']:5.0f}% {100 * r['false_opening_scan_rate']:5.1f}%"
            f" {r['centre_line_median_m']:8.2f} m {100 * r['detected_or_entrance_rate']:11.1f}%"
            + (f" {100 * r['detected_this_scan_rate']:9.1f}%" if args.history > 0.0 else "")
        )
        if args.plots and ex is not None:
            args.plots.mkdir(parents=True, exist_ok=True)
            plot_example(family, ex, args.plots / f"openings_{family}.png")
    print("\nPlain drifts: scans with a false opening")
    for k, (name, r) in enumerate(plain.items()):
        ex = r.pop("_example")
        out["plain"][name] = r
        print(f"{name:24s} {100 * r['false_opening_scan_rate']:5.1f}% of {r['poses']} scans")
        if args.plots and ex is not None:
            plot_example(f"{name}: a false opening", ex, args.plots / f"false_{name.split(',')[0]}_{k}.png")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_text(args.json, json.dumps(out, indent=1, default=float))
    return out


if __name__ == "__main__":
    main()
