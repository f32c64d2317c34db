"""``MineNav``: reactive navigation of an articulated loader along mine roadways."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .config import EnvConfig, ObservationMode, StartNoise, Steering, check_version, default_time_limit, env_id
from .observation import EDGE_BRANCH_LAYOUT, Reading, observation_type
from .sim.generator import FAMILIES, generate
from .sim.geometry import clamp, pose_on_route
from .sim.scenario import Command, Scenario
from .sim.scenario_io import SCENARIO_SUFFIXES, load_scenario
from .sim.vehicle import VehicleConfig
from .sim.world import Sensed, World

ScenarioSpec = str | os.PathLike | Scenario
REWARD_TERMS = ("progress", "lateral", "heading", "effort", "collision", "off_route", "stall", "goal")


class Outcome(NamedTuple):
    """What happened in one step, judged on the ground truth."""

    collision: bool
    success: bool
    off_route: bool
    stalled: bool
    """Less than 1 m of progress in ``task.stall_time`` s (whether or not the episode also ends)."""

    @property
    def terminated(self) -> bool:
        """The episode ends in a terminal state: a collision, the goal or off the route."""
        return self.collision or self.success or self.off_route


def _resolve_scenarios(
    spec: ScenarioSpec | Sequence[ScenarioSpec], vehicle: VehicleConfig | None = None
) -> list[str | Scenario]:
    """Family names stay names; file paths are loaded (and validated for ``vehicle``) once, here."""
    items = [spec] if isinstance(spec, (str, os.PathLike, Scenario)) else list(spec)
    if not items:
        raise ValueError(f"scenario: the list is empty; give family names {list(FAMILIES)} or scenario files")
    out: list[str | Scenario] = []
    for item in items:
        if isinstance(item, Scenario):
            out.append(item)
        elif isinstance(item, str) and item in FAMILIES:
            out.append(item)
        elif isinstance(item, (str, os.PathLike)) and Path(item).suffix.lower() in SCENARIO_SUFFIXES:
            out.append(load_scenario(item, vehicle))
        else:
            raise ValueError(
                f"scenario: {item!r} is neither a family {list(FAMILIES)} nor a {'/'.join(SCENARIO_SUFFIXES)} file"
            )
    return out


def _start_along_route(
    world: World, rng: np.random.Generator, goal_tolerance: float, clearance: float
) -> tuple[float, float, float, float]:
    """A start pose (x, y, heading) in line with the route at progress s drawn uniformly short of
    the goal, and that s. Where the loader in line there would come within ``clearance`` m of a
    wall (inside a tight turn), s steps back by 1.5 m up to nine times; then the route's start."""
    s = float(rng.uniform(0.0, max(world.route_length - goal_tolerance - 5.0, 0.0)))
    for s_k in s - 1.5 * np.arange(10):
        if s_k < 0.0:
            break
        x, y, h = pose_on_route(world.route, s_k, 0.0, 0.0)
        if world.clearance_at(x, y, h) >= clearance:
            return x, y, h, float(s_k)
    x, y, h = world.scenario.start
    return x, y, h, 0.0


class MineNavEnv(gym.Env):
    """Drive an articulated loader (LHD) along a mine roadway from a 2-D lidar, with no map.

    **Scenarios.** ``scenario=`` a family name (the paper's ``straight``, ``turn``, ``intersection``,
    ``multi_intersection``, ``irregular_intersection``, ``stope``; the real-mine layouts
    ``y_junction``, ``slashed_crosscut``, ``narrow_rough``, ``s_bend``, ``close_junctions``; and
    ``mixed``, the default: pieces of all of them in a row since v4, of the paper's alone before), a
    YAML/JSON scenario file or DXF mine plan (``load_scenario``), a ``Scenario``, or a list mixing
    these (one is drawn per reset from ``np_random``). Families are generated anew each reset from
    ``np_random``, with the shapes ``roadway`` (``RoadwayConfig``) sets.

    **Action space**: ``Box(-1, 1, (2,), float32)``

    === ========================= === === ==============================================================
    Num Name                      Min Max Meaning
    === ========================= === === ==============================================================
    0   articulation-rate command -1  1   times ``vehicle.max_articulation_rate_deg`` (15 deg/s), left +
    1   speed command             -1  1   linear to [0, ``vehicle.max_speed``] (0-4 m/s); -1 brakes to a stop
    === ========================= === === ==============================================================

    With ``steering='angle'`` action 0 is the articulation angle instead, times
    ``vehicle.max_articulation_deg`` (42 deg): each control period the joint turns towards it at the
    rate that gets there, within the same rate limit (the ``effort`` term squares that rate / the
    limit), or with ``steering_time_constant`` τ at the rate (angle commanded − angle) / τ. The PID
    follower and the oracle command rates and refuse it.

    A NaN, infinite or wrongly shaped action raises ``ValueError`` and leaves the state untouched;
    finite values outside [-1, 1] are clipped.

    **Observation space** (``observation=``; each mode is an ``ObservationType`` of
    ``mine_nav_env.observation``, chosen by ``observation_type``):

    - ``"edges"`` (default): ``Box(-1, 1, (24,), float32)``, laid out as
      ``mine_nav_env.EDGE_BRANCH_LAYOUT`` (read it by name: ``obs[EDGE_BRANCH_LAYOUT.left_distance]``;
      each value's own range below); ``(16,)`` without ``branch`` (v0, v1), laid out as
      ``EDGE_LAYOUT``, its first 16 fields. s = ``lidar.range_max``; detector angles are relative
      to the sensor's heading. The detector's heading gate follows the roadway from step to step
      (``tracking``, ``detector.EdgeTracker``; reset each episode).

    {edges_table}

      With ``branch`` (since v2), the commanded branch follows (16-23): of the openings
      ``detector.find_openings`` finds in the scan (``openings``), the nearest on the side of the
      route command (a left or right branch; for straight on, one ahead, as a stope's exit in
      its far wall); all zeros when there is none. Its axis is the branch's walls' direction when
      they are in view, else the normal to the mouth (``observation.branch_axis``); its centre
      line is placed half ``openings.branch_width`` from the branch wall in view.

    - ``"scan"``: ``Box(0, 1, (n,), float32)``: ranges / range_max, n = 541 beams by default or
      ``scan_beams`` (minimum over each group of beams). With ``scan_state`` (off by default), n + 5
      values: the ranges, then ``mine_nav_env.STATE_LAYOUT`` (speed, articulation, route command;
      the same values as in ``edges``), so that a scan-only policy can tell its speed and which
      branch to take.
    - ``"both"``: ``Dict(edges=..., scan=...)``.

    **Step**, a fixed pipeline: action check, physics (``physics.substeps`` pymunk sub-steps at
    ``physics.control_hz``, 10 Hz), sense (lidar and ground truth), observe, outcome, reward terms,
    terminated / truncated, info.

    **Reward**, the sum of named terms times ``reward.*`` weights, each term in
    ``info["reward_terms"]``: ``progress`` (m along the route this step, +), ``lateral`` (|lateral
    error| m, -), ``heading`` (|heading error| rad, -), ``effort`` (articulation command squared,
    -), ``collision`` (1 on wall contact, -), ``off_route`` (1 on leaving the roadway, -),
    ``goal`` (1 on reaching the goal, +).

    **Termination**: wall contact (``info["collision"]``: either body's rectangle within half of
    ``physics.wall_thickness`` of a wall line, tested after every sub-step; a crashed loader
    stays put), goal reached (within ``task.goal_tolerance`` m of the route's end,
    ``info["success"]``), or left the roadway (the articulation joint over
    ``task.max_route_deviation`` m from the route, ``info["off_route"]``).
    **Truncation**: ``task.time_limit`` s (default 20 s + 3 x route length / top speed), or
    stalled: less than 1 m of progress in ``task.stall_time`` s (15 s; ``info["stalled"]``).

    **Info** (ground truth, SI units): ``lateral_error`` (m, left +), ``heading_error`` (rad),
    ``progress`` (m), ``distance_to_goal`` (m along the route), ``collision``, ``success``,
    ``is_success`` (the same, as stable-baselines3 reads it), ``off_route``, ``stalled``,
    ``true_left_distance``/``true_left_angle``/``true_right_distance``/
    ``true_right_angle`` (the nominal walls at +-90 deg in the sensor frame, m and rad, NaN if
    out of range), ``true_openings`` (the roadway's 8 nearest branch mouths within lidar range,
    sensor frame: an (8, 7) array of rows 1 (a mouth), the bearing of the mouth's centre (rad),
    its range (m), the branch axis (rad), the mouth's width along the wall (m), the branch's width
    (m), 1 if the route takes it; nearest first, rows of zeros after the last; from the
    generator's junction geometry, all zeros for scenario files without it), ``clearance``
    (smallest distance from the loader's two rectangles to a wall line, m; inf when none is
    within 2 m), ``route_command`` (0 left, 1 straight, 2 right), ``speed`` (m/s),
    ``articulation`` (rad), ``pose`` (x, y, heading of the joint), ``reward_terms``,
    ``scenario`` (name), ``time`` (s).

    **Start.** ``reset`` puts the loader at rest at the scenario's start, both bodies in line,
    offset across the route by up to ``task.start_lateral_noise`` (0.4 m) and turned by up to
    ``task.start_heading_noise_deg`` (5 deg), drawn uniformly. Since v1
    (``task.start_noise='clear'``) that draw is scaled down, in steps of a twentieth, until both
    bodies keep ``task.start_clearance`` (0.35 m; v0-v3 0.2 m) from every wall, down to the exact start: a
    drivable scenario never starts in contact, however narrow.
    With ``task.start_along_route`` p > 0 (a training curriculum; 0 by default), an episode
    starts with probability p at a point drawn uniformly along the route short of the goal, in
    line with the route there (stepped back where the loader would not fit), with the same noise.

    **Options.** ``config=`` an ``EnvConfig`` or mapping, and/or its fields as keywords
    (``physics``, ``vehicle``, ``lidar``, ``lidar_noise``, ``detector``, ``tracking``, ``openings``,
    ``roadway``, ``reward``, ``task`` as mappings or dataclasses; ``observation``; ``scan_beams``; ``scan_state``;
    ``branch``; ``steering``; ``steering_time_constant``); unknown names raise with the valid ones
    listed. ``version=`` (set by the registered ID; default the newest): the env version whose
    defaults fill the fields not given (``mine_nav_env.config.VERSIONS``).
    ``reset(options={"scenario": ...})`` forces the next scenario.

    All randomness comes from ``np_random``: the same seed gives identical observations,
    rewards and infos.

    **Version history**

    - v5: the arms of a generated junction that the route does not take (side branches, and the
      drift beyond a turn) run 15-40 m past its centre, drawn per arm (``roadway.branch_length``;
      v0-v4: 15 m, a dead end that the 20 m lidar sees from the junction). A policy trained on v4
      took a Y's branch only when the drift straight on visibly ended
      (``docs/reports/2026-12-23-generalisation.md``). Everything else as in v4.
    - v4: the generated roadways are laid as real mines lay them, not in one shape
      (``RoadwayConfig``'s defaults; v0-v3 keep ``mine_nav_env.config.V3_ROADWAYS``): drift widths
      4-7 m; square junctions' branches 0.8-1.25 times the drift's width, at 90 +- 15 deg; junction
      turns with a bell 40 % of the time, mined out 0-2 m along the turn, rock corners cut back to
      0-6 m, on a route arc of 1-2.5 drift widths and at least 6 m; curves of 7-25 m radius turning
      20-135 deg; 0-30 m of straight before the first piece; wall roughness 0-0.15 m; mixed
      roadways of every family's pieces with 3-20 m between them; every roadway redrawn until the
      loader fits along its route (``roadway.fit_clearance``, ``fit_yaw_deg``). Starts keep 0.35 m
      from the walls (``task.start_clearance``; v3 0.2). Observations, rewards and dynamics as in
      v3. New, off by default: ``lidar_noise`` (the lidar's noise drawn per episode). A policy
      trained on v3's roadways stopped or drove straight on at junctions without the v3 turns'
      widening (``docs/reports/2026-12-23-generalisation.md``).
    - v3: the commanded branch's axis and centre line also come from a wall across the heading,
      the far wall of a T's two branches (``openings.axis_min_share`` 0.3, v2 0.6:
      ``mine_nav_env.config.V3_OPENINGS``). Observation layout, rewards, dynamics and roadways as
      in v2; the shipped models were retrained on it.
    - v2: the ``edges`` observation carries the commanded branch (``branch``, eight values after
      v1's sixteen, which are unchanged). Rewards, dynamics and roadways as in v1.
      Later, without a version change (the default behaviour is unchanged): the ``steering`` (and
      ``steering_time_constant``),
      ``task.start_along_route`` and ``scan_state`` options; the ``reward.stall`` term (weight 0;
      ``info["reward_terms"]`` gained its key); the detector's openings defaults
      changed, and every version fills ``openings`` with the settings v2 was built with
      (``mine_nav_env.config.V2_OPENINGS``); five new families (``y_junction`` to
      ``close_junctions``; the existing ones are unchanged).
    - v1: the loader placed exactly at the start pose (``physics.exact_placement``; v0 turned
      each body about its centre of mass after placing it, so at any start heading but 0 the
      joint began off the start and the bodies apart); starts within the footprint's clearance
      (``task.start_noise='clear'``; in v0 the start noise put the rear corner on a wall in about
      1 % of episodes); generated junction turns mined out 6 m into the branch
      (``roadway.exit_widening=6``) and mixed roadways back to their design width after a
      junction (``roadway.design_width_after_junction``): every generated roadway is drivable
      by the oracle (README, drivability). Observations, rewards and dynamics as in v0.
      ``MineNav-v0`` still gives v0.
    - v0: the loader, lidar, detector features (tracked heading gate) and reward described here.
      Later, without a version change (observations, rewards and dynamics unchanged):
      ``info["true_openings"]``.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: ScenarioSpec | Sequence[ScenarioSpec] = "mixed",
        observation: str | ObservationMode | None = None,
        render_mode: str | None = None,
        scan_beams: int | None = None,
        config: EnvConfig | Mapping[str, Any] | None = None,
        version: int | None = None,
        **options: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode: {render_mode!r} is not valid; valid options: {self.metadata['render_modes']}"
            )
        merged = dict(vars(config)) if isinstance(config, EnvConfig) else dict(config or {})
        merged.update(options)
        if observation is not None:
            merged["observation"] = observation
        if scan_beams is not None:
            merged["scan_beams"] = scan_beams
        self.version = check_version(version)
        self._id = env_id(self.version)
        self.config = cfg = EnvConfig.from_options(merged, self.version)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": cfg.physics.control_hz}
        self._scenarios = _resolve_scenarios(scenario, cfg.vehicle)

        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._observation = observation_type(cfg)
        self.observation_space = self._observation.space
        self._max_speed = cfg.vehicle.max_speed
        self._max_rate = cfg.vehicle.max_articulation_rate
        self._dt = cfg.physics.dt
        self._angle_time = cfg.steering_time_constant or self._dt
        self._max_articulation = cfg.vehicle.max_articulation
        self._angle_steering = cfg.steering is Steering.ANGLE
        self._world: World | None = None
        self._renderer: Any = None
        self._last_scan: np.ndarray | None = None

    # ------------------------------------------------------------------ gym API

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        rng = self.np_random
        options = dict(options or {})
        bad = sorted(set(options) - {"scenario"})
        if bad:
            raise ValueError(f"reset options: unknown key(s) {bad}; valid keys: ['scenario']")
        if "scenario" in options:
            item = _resolve_scenarios(options["scenario"], self.config.vehicle)[0]
        else:
            item = self._scenarios[int(rng.integers(len(self._scenarios)))]
        scenario = generate(item, rng, self.config.roadway) if isinstance(item, str) else item
        task = self.config.task
        x, y, h = scenario.start
        s_start, world = 0.0, None
        if task.start_along_route > 0.0 and rng.random() < task.start_along_route:
            world = World(scenario, self.config.vehicle, self.config.lidar, self.config.physics, scenario.start)
            x, y, h, s_start = _start_along_route(world, rng, task.goal_tolerance, task.start_clearance)
        lat = float(rng.uniform(-1.0, 1.0)) * task.start_lateral_noise
        dh = math.radians(float(rng.uniform(-1.0, 1.0)) * task.start_heading_noise_deg)

        def perturbed(k: float) -> tuple[float, float, float]:
            return x - math.sin(h) * k * lat, y + math.cos(h) * k * lat, h + k * dh

        start = perturbed(1.0)
        if world is None:
            world = World(scenario, self.config.vehicle, self.config.lidar, self.config.physics, start)
        else:
            world.place(start)
        if self._world is not None:  # the world just built replaces it
            self._world.release()
        self._world = world
        if self.config.lidar_noise:
            world.set_lidar_noise(*self.config.lidar_noise.draw(self.config.lidar, rng))
        if task.start_noise is StartNoise.CLEAR and world.clearance() < task.start_clearance:
            # the largest fraction of the draw that keeps the footprint clear; the exact start at worst
            k = next(
                (k for k in np.linspace(0.9, 0.1, 9) if world.clearance_at(*perturbed(k)) >= task.start_clearance), 0.0
            )
            start = perturbed(float(k))
            world.place(start)
        self._time = 0.0
        self._s, _, _ = self._world.route_state(start[0], start[1], start[2], s_start)
        self._time_limit = task.time_limit or default_time_limit(
            self._world.route_length, self.config.vehicle.max_speed
        )
        self._stall_mark = (self._s, 0.0)  # (progress, time) when progress last grew by 1 m
        self._observation.reset()
        sensed = self._sense()
        obs = self._observe(sensed)
        info = self._info(sensed, Outcome(self._world.collided, False, False, False), dict.fromkeys(REWARD_TERMS, 0.0))
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if self._world is None:
            raise RuntimeError(f"{self._id}: call reset() before step()")
        steer, speed = self._check_action(action)
        s_before = self._s
        steer = self._simulate(steer, speed)
        sensed = self._sense()
        obs = self._observe(sensed)
        outcome = self._outcome(sensed)
        terms = self._reward_terms(sensed, outcome, s_before, steer)
        reward = self._reward(terms)
        terminated = outcome.terminated
        truncated = self._is_truncated(terminated, outcome.stalled)
        info = self._info(sensed, outcome, terms)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    # ------------------------------------------------------------------ the step's stages

    def _check_action(self, action: Any) -> tuple[float, float]:
        """The action as (steer, speed) in [-1, 1]; raises ``ValueError`` before anything moves."""
        if type(action) is np.ndarray and action.shape == (2,) and action.dtype.kind == "f":
            a0, a1 = action.tolist()
            if math.isfinite(a0) and math.isfinite(a1):
                return clamp(a0, -1.0, 1.0), clamp(a1, -1.0, 1.0)
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"{self._id}: action must be a numeric array of shape (2,), got {action!r}") from None
        if a.shape != (2,):
            raise ValueError(f"{self._id}: action must have shape (2,), got shape {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"{self._id}: action must be finite, got {a.tolist()}")
        return float(np.clip(a[0], -1.0, 1.0)), float(np.clip(a[1], -1.0, 1.0))

    def _simulate(self, steer: float, speed: float) -> float:
        """Physics: one control period with the articulation-rate and speed commands held. Returns
        the rate command / the rate limit (``steer`` itself, unless ``steering`` is 'angle')."""
        if self._angle_steering:
            _, _, heading, rear_heading = self._world.pose
            needed = (steer * self._max_articulation - (heading - rear_heading)) / (self._angle_time * self._max_rate)
            steer = clamp(needed, -1.0, 1.0)
        self._world.step(steer * self._max_rate, (speed + 1.0) * 0.5 * self._max_speed)
        self._time += self._dt
        return steer

    def _sense(self) -> Sensed:
        """The lidar scan and the ground truth at the new pose; the progress moves on."""
        sensed = self._world.sense(self.np_random, self._s)
        self._last_scan = sensed.ranges
        self._s = sensed.progress
        return sensed

    def _observe(self, sensed: Sensed) -> Any:
        """The observation of the configured type (``observation.OBSERVATION_TYPES``) from a sensed scan."""
        world = self._world
        _, _, heading, rear_heading = world.pose
        reading = Reading(
            sensed.ranges, sensed.scaled, world.speed, heading - rear_heading, world.next_command(self._s)
        )
        return self._observation.observe(reading, self.np_random)

    def _outcome(self, sensed: Sensed) -> Outcome:
        task, world = self.config.task, self._world
        collision = world.collided
        success = world.route_length - self._s <= task.goal_tolerance and not collision
        return Outcome(collision, success, abs(sensed.lateral_error) > task.max_route_deviation, self._is_stalled())

    def _reward_terms(self, sensed: Sensed, outcome: Outcome, s_before: float, steer: float) -> dict[str, float]:
        """The unweighted reward terms of this step (see the class docstring), by name."""
        return {
            "progress": self._s - s_before, "lateral": abs(sensed.lateral_error),
            "heading": abs(sensed.heading_error), "effort": steer * steer, "collision": float(outcome.collision),
            "off_route": float(outcome.off_route and not outcome.collision),
            "stall": float(outcome.stalled and not outcome.terminated), "goal": float(outcome.success),
        }  # fmt: skip

    def _reward(self, t: dict[str, float]) -> float:
        w = self.config.reward
        return (
            w.progress * t["progress"] - w.lateral * t["lateral"] - w.heading * t["heading"]
            - w.effort * t["effort"] - w.collision * t["collision"] - w.off_route * t["off_route"]
            - w.stall * t["stall"] + w.goal * t["goal"]
        )  # fmt: skip

    def _is_stalled(self) -> bool:
        """Less than 1 m of progress in ``task.stall_time`` s (and the stall mark moves on)."""
        if self._s >= self._stall_mark[0] + 1.0:
            self._stall_mark = (self._s, self._time)
        stall_time = self.config.task.stall_time
        return stall_time is not None and self._time - self._stall_mark[1] >= stall_time

    def _is_truncated(self, terminated: bool, stalled: bool) -> bool:
        return not terminated and (self._time >= self._time_limit - 1e-9 or stalled)

    def _info(self, sensed: Sensed, outcome: Outcome, terms: dict[str, float]) -> dict[str, Any]:
        world = self._world
        s = self._s
        x, y, heading, rear_heading = world.pose
        left_d, left_a, right_d, right_a = sensed.true_walls
        return {
            "lateral_error": sensed.lateral_error,
            "heading_error": sensed.heading_error,
            "progress": s,
            "distance_to_goal": max(0.0, world.route_length - s),
            "collision": outcome.collision,
            "success": outcome.success,
            "is_success": outcome.success,
            "off_route": outcome.off_route,
            "stalled": outcome.stalled,
            "true_left_distance": left_d,
            "true_left_angle": left_a,
            "true_right_distance": right_d,
            "true_right_angle": right_a,
            "true_openings": world.true_openings(sensed.sensor),
            "route_command": int(world.next_command(s)),
            "clearance": world.clearance(),
            "speed": world.speed,
            "articulation": heading - rear_heading,
            "pose": (x, y, heading),
            "scenario": world.scenario.name,
            "time": self._time,
            "reward_terms": terms,
        }

    # ------------------------------------------------------------------ helpers for agents and tools

    @property
    def scenario(self) -> Scenario | None:
        """The current scenario (None before the first reset)."""
        return self._world.scenario if self._world else None

    @property
    def last_scan(self) -> np.ndarray | None:
        """The lidar ranges of the last reset or step, m, at the lidar's full resolution, whatever
        the observation (None before the first reset): for viewers and tools, not for agents."""
        return self._last_scan

    # ------------------------------------------------------------------ rendering

    def render(self) -> np.ndarray | None:
        if self.render_mode is None or self._world is None:
            return None
        from .render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(human=self.render_mode == "human", fps=self.metadata["render_fps"])
        sensor = self._world.sensor_pose()
        c, s = math.cos(sensor[2]), math.sin(sensor[2])
        lines = []
        for rec in self._observation.edge_lines():
            if rec[0] > 0:
                p = np.array([[rec[3], rec[4]], [rec[5], rec[6]]])
                lines.append(
                    np.column_stack([sensor[0] + c * p[:, 0] - s * p[:, 1], sensor[1] + s * p[:, 0] + c * p[:, 1]])
                )
        frame = self._renderer.draw(self._world.snapshot(self._last_scan, lines))
        return frame if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        if self._world is not None:
            self._world.release()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state


# the placeholder stands at the docstring's own indentation, so that formatters leave the docstring be
MineNavEnv.__doc__ = (MineNavEnv.__doc__ or "").replace("    {edges_table}", EDGE_BRANCH_LAYOUT.table(indent="      "))

__all__ = ["Command", "MineNavEnv", "Outcome"]
