"""Look at a scenario before training on it: ``python -m mine_nav_env.show FILE_OR_FAMILY``.

Draws the walls, the route with its junction commands, the loader's footprint at the start, the
goal and, for generated roadways, the branch mouths. A file that fails validation is drawn all
the same, with the problem (the wall a footprint meets, the wall a route crosses) in red next to
the error message, and the command exits with status 1. ``--drive CONTROLLER`` also drives one
episode and draws its path; ``--gif`` animates it with the lidar points and the detected edges.

Controllers come from the ``mine_nav.controllers`` entry points (``pid``, ``pid-left``,
``pid-right``, ``oracle``, ``ppo:PATH`` from ``agents``), so the env package does not import
the agents that drive it.

Examples::

    python -m mine_nav_env.show scenarios/y_left_40.yaml --out y.png
    python -m mine_nav_env.show irregular_intersection --seed 3 --drive pid --gif pid.gif
    python -m mine_nav_env.show level-3.dxf --plan-walls-layer DRIVES --plan-route-layer CENTRELINE
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Callable
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

import numpy as np

from detector import find_openings
from mine_nav_common.cli import ArgumentParser, nearest
from mine_nav_common.options import add_config_arguments, config_from_arguments

from .config import LATEST_VERSION, VERSIONS, EnvConfig, ObservationMode, env_id
from .env import MineNavEnv
from .observation import edge_tracker
from .sim.dxf import PlanConfig
from .sim.generator import FAMILIES
from .sim.geometry import cumulative_length
from .sim.scenario import Command, Scenario, ScenarioError
from .sim.scenario_io import SCENARIO_SUFFIXES, load_scenario
from .sim.vehicle import VehicleConfig, body_corners
from .sim.world import sensor_pose

CONTROLLERS = "mine_nav.controllers"
"""Entry-point group of controller factories ``(spec, env) -> controller`` with ``observation``,
``reset()`` and ``act(obs, info)``; ``ppo:PATH`` is looked up as ``ppo``."""
_COMMAND_TEXT = {Command.LEFT: "left", Command.STRAIGHT: "straight", Command.RIGHT: "right"}


@dataclasses.dataclass
class Drive:
    """One driven episode: the joint's path, and the frames drawn for the animation."""

    controller: str
    path: np.ndarray
    outcome: str
    frames: list[dict[str, Any]]


def footprint(pose: tuple[float, float, float], vehicle: VehicleConfig, rear_heading: float | None = None) -> list:
    """The two bodies' rectangles (4 x 2 corner arrays, m) with the joint at ``pose``."""
    x, y, th = pose
    front, rear = vehicle.boxes
    return [body_corners(pose, front), body_corners((x, y, th if rear_heading is None else rear_heading), rear)]


def resolve(
    spec: str, vehicle: VehicleConfig, seed: int, plan: PlanConfig, version: int | None = None
) -> tuple[Scenario | None, ScenarioError | None]:
    """The scenario named by ``spec`` (a family's roadway as env ``version``'s ``reset(seed=seed)``
    draws it, or a file) and the validation error it raises, if any: then the scenario is the file
    read without the footprint check, or None when even that fails."""
    if spec in FAMILIES:
        env = MineNavEnv(scenario=spec, version=version)
        env.reset(seed=seed)
        return env.scenario, None
    if Path(spec).suffix.lower() not in SCENARIO_SUFFIXES:
        raise ScenarioError(
            f"{spec}: neither a family{nearest(spec, FAMILIES)} ({', '.join(FAMILIES)}) "
            f"nor a {'/'.join(SCENARIO_SUFFIXES)} file"
        )
    kwargs = dataclasses.asdict(plan) if Path(spec).suffix.lower() == ".dxf" else {}
    try:
        return load_scenario(spec, vehicle, **kwargs), None
    except ScenarioError as error:
        try:  # read the walls and the route alone, to draw what fails
            return load_scenario(spec, vehicle, lenient=True, **kwargs), error
        except ScenarioError:
            return None, error


def make_controller(spec: str, env: MineNavEnv) -> Any:
    """A controller from the ``mine_nav.controllers`` entry points; raises with the ones installed."""
    found = {ep.name: ep for ep in entry_points(group=CONTROLLERS)}
    name = spec.split(":", 1)[0]
    if name not in found:
        raise ValueError(
            f"--drive: no controller {name!r}{nearest(name, found)}; installed: {sorted(found)} (ppo takes ppo:PATH)"
        )
    return found[name].load()(spec, env)


def drive(
    scenario: str | Scenario, spec: str, seed: int, config: EnvConfig, every: int, version: int | None = None
) -> Drive:
    """Drive the episode ``reset(seed=seed)`` of ``scenario`` (a family or a ``Scenario``) with the
    controller ``spec`` in env ``version`` (with ``config``), keeping every ``every``-th frame."""

    def make_env(config: EnvConfig, observation: str) -> MineNavEnv:
        return MineNavEnv(
            scenario=scenario, config=dataclasses.replace(config, observation=observation), version=version
        )

    env = make_env(config, ObservationMode.BOTH)
    ctrl = make_controller(spec, env)
    options = getattr(ctrl, "env_options", None) or {}
    if options or ctrl.observation != ObservationMode.BOTH.value:  # a policy drives the interface it was trained on
        env.close()
        config = config.with_options(options)
        env = make_env(config, ctrl.observation)
        ctrl = make_controller(spec, env)  # bound to the env it drives
    tracker = edge_tracker(config)
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    ctrl.reset()
    path, frames, step = [info["pose"][:2]], [], 0
    while True:
        ranges = env.last_scan
        result = tracker.detect(ranges, rng=rng)  # every scan, so that the heading gate tracks as in the env
        if step % every == 0:
            frames.append(_frame(info, ranges, result, config, path))
        obs, _, terminated, truncated, info = env.step(ctrl.act(obs, info))
        path.append(info["pose"][:2])
        step += 1
        if terminated or truncated:
            break
    frames.append(_frame(info, env.last_scan, None, config, path))
    outcome = (
        "reached the goal"
        if info["success"]
        else "collision"
        if info["collision"]
        else "left the roadway"
        if info["off_route"]
        else "stalled"
        if info["stalled"]
        else "time limit"
    )
    env.close()
    return Drive(spec, np.array(path), f"{outcome} after {step} steps ({info['time']:.1f} s)", frames)


def _frame(info: dict, ranges: np.ndarray, result: Any, config: EnvConfig, path: list) -> dict[str, Any]:
    """What one animation frame shows, in the world frame."""
    x, y, th = info["pose"]
    lid = config.lidar
    sx, sy, sth = sensor_pose(x, y, th, lid.mount)
    cs, sn = math.cos(sth), math.sin(sth)

    def world(p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=np.float64).reshape(-1, 2)
        return np.column_stack([sx + cs * p[:, 0] - sn * p[:, 1], sy + sn * p[:, 0] + cs * p[:, 1]])

    hit = ranges < lid.range_max
    points = world(np.column_stack([ranges * np.cos(lid.angles), ranges * np.sin(lid.angles)])[hit])
    edges, openings = [], []
    if result is not None:
        edges = [world(np.array([w.start, w.end])) for w in (result.left, result.right) if w is not None]
        openings = [world(np.array([o.start, o.end])) for o in find_openings(result)]
    articulation = float(info["articulation"])
    return {
        "pose": (x, y, th),
        "rear_heading": th - articulation,
        "points": points,
        "edges": edges,
        "openings": openings,
        "path": np.array(path),
        "time": float(info["time"]),
    }


def _draw_scenario(ax: Any, scenario: Scenario, vehicle: VehicleConfig, config: EnvConfig) -> None:
    for wall in scenario.walls:
        ax.plot(wall[:, 0], wall[:, 1], color="0.25", lw=1.2)
    route = scenario.route
    ax.plot(route[:, 0], route[:, 1], "--", color="tab:blue", lw=1, label="route")
    s = cumulative_length(route)
    for j in scenario.junctions:
        jx, jy = np.interp(j.s, s, route[:, 0]), np.interp(j.s, s, route[:, 1])
        ax.plot(jx, jy, "D", color="tab:purple", ms=6)
        ax.annotate(_COMMAND_TEXT[j.command], (jx, jy), textcoords="offset points", xytext=(6, 6), color="tab:purple")
    for m in scenario.mouths():
        ax.annotate(
            "",
            (m.centre[0] + 3 * math.cos(m.axis), m.centre[1] + 3 * math.sin(m.axis)),
            m.centre,
            arrowprops={"arrowstyle": "->", "color": "tab:green" if m.taken else "tab:olive"},
        )
    for k, body in enumerate(footprint(scenario.start, vehicle)):
        ax.fill(body[:, 0], body[:, 1], color="tab:orange", alpha=0.6, label="start footprint" if k == 0 else None)
    gx, gy = route[-1]
    ax.add_patch(_circle((gx, gy), config.task.goal_tolerance, "tab:green", "goal"))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _circle(centre: tuple[float, float], radius: float, colour: str, label: str) -> Any:
    from matplotlib.patches import Circle

    return Circle(centre, radius, fill=False, color=colour, lw=2, label=label)


def _draw_problem(ax: Any, error: ScenarioError, vehicle: VehicleConfig) -> None:
    if error.wall is not None:
        x1, y1, x2, y2 = error.wall
        ax.plot([x1, x2], [y1, y2], color="red", lw=4, label="problem")
    if error.pose is not None:
        for body in footprint(error.pose, vehicle):
            ax.fill(body[:, 0], body[:, 1], color="red", alpha=0.35)


def figure(
    scenario: Scenario,
    error: ScenarioError | None,
    config: EnvConfig,
    run: Drive | None,
    out: Path,
) -> Path:
    """Draw the scenario (and a drive's path, and a validation problem) to the PNG ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 7))
    _draw_scenario(ax, scenario, config.vehicle, config)
    n = len(scenario.junctions)
    title = f"{scenario.name}: route {_route_length(scenario):.0f} m, {n} junction{'' if n == 1 else 's'}"
    if run is not None:
        ax.plot(run.path[:, 0], run.path[:, 1], color="tab:red", lw=1.5, label=f"{run.controller}: {run.outcome}")
    if error is not None:
        _draw_problem(ax, error, config.vehicle)
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    if error is not None:  # below the drawing, so that it hides nothing
        ax.set_xlabel(f"x (m)\n\n{_wrap(str(error))}", color="red", fontsize=9)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def animate(scenario: Scenario, run: Drive, config: EnvConfig, out: Path, fps: float) -> Path:
    """The drive as a GIF: the whole roadway with the path so far, and a 40 m view around the
    loader with the lidar points, the detected edges and openings."""
    import imageio.v2 as imageio
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (whole, near) = plt.subplots(1, 2, figsize=(11, 5.2))
    for ax in (whole, near):
        for wall in scenario.walls:
            ax.plot(wall[:, 0], wall[:, 1], color="0.25", lw=1.0)
        ax.plot(scenario.route[:, 0], scenario.route[:, 1], "--", color="tab:blue", lw=0.8)
        ax.set_aspect("equal")
    (trail,) = whole.plot([], [], color="tab:red", lw=1.5)
    (points,) = near.plot([], [], ".", color="tab:cyan", ms=3, zorder=5)
    dynamic: list[Any] = []
    images = []
    for frame in run.frames:
        for artist in dynamic:
            artist.remove()
        dynamic = []
        trail.set_data(frame["path"][:, 0], frame["path"][:, 1])
        points.set_data(frame["points"][:, 0], frame["points"][:, 1])
        for ax in (whole, near):
            for body in footprint(frame["pose"], config.vehicle, frame["rear_heading"]):
                dynamic += ax.fill(body[:, 0], body[:, 1], color="tab:orange", alpha=0.8)
        for line in frame["edges"]:
            dynamic += near.plot(line[:, 0], line[:, 1], color="tab:green", lw=2.5, alpha=0.8, zorder=6)
        for line in frame["openings"]:
            dynamic += near.plot(line[:, 0], line[:, 1], color="tab:purple", lw=4, alpha=0.7, zorder=6)
        x, y, _ = frame["pose"]
        near.set_xlim(x - 20, x + 20)
        near.set_ylim(y - 20, y + 20)
        near.set_title(f"t = {frame['time']:.1f} s: lidar, edges (green), openings (purple)", fontsize=9)
        whole.set_title(f"{scenario.name}, {run.controller}", fontsize=9)
        fig.canvas.draw()
        images.append(np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy())
    whole.set_title(f"{scenario.name}, {run.controller}: {run.outcome}", fontsize=9)
    fig.canvas.draw()
    images.append(np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy())
    plt.close(fig)
    out.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(out, images, duration=1.0 / fps, loop=0)
    return out


def _route_length(scenario: Scenario) -> float:
    return float(np.hypot(*np.diff(scenario.route, axis=0).T).sum())


def _wrap(text: str, width: int = 110) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width))


def main(argv: list[str] | None = None, log: Callable[[str], None] = print, prog: str | None = None) -> int:
    ap = ArgumentParser(
        prog=prog or "python -m mine_nav_env.show",
        description=__doc__.split("\n\n")[0],
        epilog="example: python -m mine_nav_env.show scenarios/y_left_40.yaml --drive pid --gif y.gif",
    )
    ap.add_argument("scenario", help=f"a family {list(FAMILIES)} or a scenario file ({', '.join(SCENARIO_SUFFIXES)})")
    ap.add_argument("--seed", type=int, default=0, help="the generated roadway's seed, and the episode's")
    ap.add_argument("--out", help="PNG to write (default: show_<name>.png)")
    ap.add_argument(
        "--drive", metavar="CONTROLLER", help="drive one episode: pid, pid-left, pid-right, oracle or ppo:PATH"
    )
    ap.add_argument("--gif", help="with --drive: animate the episode to this GIF")
    ap.add_argument("--every", type=int, default=3, help="with --gif: draw every this many steps")
    ap.add_argument(
        "--env-version",
        type=int,
        default=LATEST_VERSION,
        choices=sorted(VERSIONS),
        help=f"the env version whose roadways and settings (the openings finder's too) are drawn and driven "
        f"(default: the newest, {env_id()})",
    )
    add_config_arguments(ap, PlanConfig, "plan")
    args = ap.parse_args(argv)
    if args.gif and not args.drive:
        ap.error("--gif needs --drive")
    if args.every < 1:
        ap.error("--every must be >= 1")
    config = EnvConfig.from_options({}, args.env_version)
    try:
        plan = config_from_arguments(args, PlanConfig, "plan")
        scenario, error = resolve(args.scenario, config.vehicle, args.seed, plan, args.env_version)
    except (ScenarioError, ValueError) as exc:
        ap.error(str(exc))
    if scenario is None:  # not even its walls and route can be read
        ap.error(str(error))
    name = scenario.name
    run = None
    if args.drive and error is not None:
        log(f"{args.drive}: not driven, the file fails validation")
    elif args.drive:
        try:
            source = args.scenario if args.scenario in FAMILIES else scenario
            run = drive(source, args.drive, args.seed, config, args.every, args.env_version)
        except ValueError as exc:
            ap.error(str(exc))
        log(f"{args.drive}: {run.outcome}")
    out = figure(scenario, error, config, run, Path(args.out or f"show_{name}.png"))
    log(f"wrote {out}")
    if run is not None and args.gif:
        log(f"wrote {animate(scenario, run, config, Path(args.gif), config.physics.control_hz / args.every)}")
    if error is not None:
        print(f"error: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
