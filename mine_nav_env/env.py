"""``MineNav-v0``: reactive navigation of an articulated loader along mine roadways."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from detector import EdgeTracker

from .config import EnvConfig, ObservationMode, default_time_limit
from .sim.geometry import clamp
from .sim.roadways import FAMILIES, Command, Scenario, generate, load_scenario
from .sim.world import World

ScenarioSpec = str | os.PathLike | Scenario
N_EDGE_OBS = 16
N_FEATURES = 11  # detector.EdgeResult.features


def _resolve_scenarios(spec: ScenarioSpec | Sequence[ScenarioSpec]) -> list[str | Scenario]:
    """Family names stay names; file paths are loaded (and validated) once, here."""
    items = [spec] if isinstance(spec, (str, os.PathLike, Scenario)) else list(spec)
    if not items:
        raise ValueError(f"scenario: the list is empty; give family names {list(FAMILIES)} or scenario files")
    out: list[str | Scenario] = []
    for item in items:
        if isinstance(item, Scenario):
            out.append(item)
        elif isinstance(item, str) and item in FAMILIES:
            out.append(item)
        elif isinstance(item, (str, os.PathLike)) and Path(item).suffix.lower() in (".yaml", ".yml", ".json"):
            out.append(load_scenario(item))
        else:
            raise ValueError(f"scenario: {item!r} is neither a family {list(FAMILIES)} nor a .yaml/.yml/.json file")
    return out


class MineNavEnv(gym.Env):
    """Drive an articulated loader (LHD) along a mine roadway from a 2-D lidar, with no map.

    **Scenarios.** ``scenario=`` a family name (``straight``, ``turn``, ``intersection``,
    ``multi_intersection``, ``irregular_intersection``, ``stope``, ``mixed``; default ``mixed``),
    a YAML/JSON scenario file, a ``Scenario``, or a list mixing these (one is drawn per reset from
    ``np_random``). Families are generated anew each reset from ``np_random``.

    **Action.** ``Box(-1, 1, (2,), float32)``: [articulation-rate command, speed command];
    the first scales to +- ``vehicle.max_articulation_rate_deg`` (15 deg/s), the second maps
    [-1, 1] linearly to [0, ``vehicle.max_speed``] (0-4 m/s; forward only, -1 brakes to a stop).
    A NaN, infinite or wrongly shaped action raises ``ValueError`` and leaves the state untouched;
    finite values outside [-1, 1] are clipped.

    **Observation** (``observation=``):

    - ``"edges"`` (default): ``Box(-1, 1, (16,), float32)``: the detector's 11 features
      (``detector.EdgeResult.features``: per side valid flag, distance / range_max, angle /
      (pi/2); width / (2 range_max), centre offset / range_max, centre heading / (pi/2); per
      side how far ahead the edge reaches / range_max; angles relative to the sensor's
      heading), then speed / max_speed, articulation / max articulation, and the next
      junction's command one-hot [left, straight, right]. The detector's heading gate follows
      the roadway from step to step (``tracking``, ``detector.EdgeTracker``; reset each episode).
    - ``"scan"``: ``Box(0, 1, (n,), float32)``: ranges / range_max, n = 541 beams by default or
      ``scan_beams`` (minimum over each group of beams).
    - ``"both"``: ``Dict(edges=..., scan=...)``.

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
    out of range), ``clearance`` (smallest distance from the loader's two rectangles to a wall line, m;
    inf when none is within 2 m), ``route_command`` (0 left, 1 straight, 2 right), ``speed`` (m/s),
    ``articulation`` (rad), ``pose`` (x, y, heading of the joint), ``reward_terms``,
    ``scenario`` (name), ``time`` (s).

    **Options.** ``config=`` an ``EnvConfig`` or mapping, and/or its fields as keywords
    (``physics``, ``vehicle``, ``lidar``, ``detector``, ``tracking``, ``roadway``, ``reward``,
    ``task`` as mappings or dataclasses; ``observation``; ``scan_beams``); unknown names raise
    with the valid ones listed. ``reset(options={"scenario": ...})`` forces the next scenario.

    Control runs at ``physics.control_hz`` (10 Hz) with ``physics.substeps`` pymunk sub-steps.
    All randomness comes from ``np_random``: the same seed gives identical observations.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: ScenarioSpec | Sequence[ScenarioSpec] = "mixed",
        observation: str | ObservationMode | None = None,
        render_mode: str | None = None,
        scan_beams: int | None = None,
        config: EnvConfig | Mapping[str, Any] | None = None,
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
        self.config = cfg = EnvConfig.from_options(merged)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": cfg.physics.control_hz}
        self._scenarios = _resolve_scenarios(scenario)

        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        n_beams = cfg.lidar.n_beams
        self._n_scan = cfg.scan_beams or n_beams
        self._groups = (
            None if self._n_scan == n_beams else np.linspace(0, n_beams, self._n_scan + 1).astype(np.int64)[:-1]
        )
        self._mode = cfg.observation
        self._range_max = cfg.lidar.range_max
        self._max_speed = cfg.vehicle.max_speed
        self._max_rate = cfg.vehicle.max_articulation_rate
        self._dt = cfg.physics.dt
        self._max_articulation = cfg.vehicle.max_articulation
        edges = spaces.Box(-1.0, 1.0, (N_EDGE_OBS,), np.float32)
        scan = spaces.Box(0.0, 1.0, (self._n_scan,), np.float32)
        mode = cfg.observation
        self.observation_space = (
            edges
            if mode is ObservationMode.EDGES
            else scan
            if mode is ObservationMode.SCAN
            else spaces.Dict({"edges": edges, "scan": scan})
        )
        self._detector = EdgeTracker(
            cfg.lidar.angles, cfg.detector, cfg.tracking, heading=-math.radians(cfg.lidar.mount_heading_deg)
        )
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
            item = _resolve_scenarios(options["scenario"])[0]
        else:
            item = self._scenarios[int(rng.integers(len(self._scenarios)))]
        scenario = generate(item, rng, self.config.roadway) if isinstance(item, str) else item
        task = self.config.task
        x, y, h = scenario.start
        lat = float(rng.uniform(-1.0, 1.0)) * task.start_lateral_noise
        dh = math.radians(float(rng.uniform(-1.0, 1.0)) * task.start_heading_noise_deg)
        start = (x - math.sin(h) * lat, y + math.cos(h) * lat, h + dh)
        self._world = World(scenario, self.config.vehicle, self.config.lidar, self.config.physics, start)
        self._time = 0.0
        self._s, _, _ = self._world.route_state(start[0], start[1], start[2], 0.0)
        self._time_limit = task.time_limit or default_time_limit(
            self._world.route_length, self.config.vehicle.max_speed
        )
        self._stall_mark = (self._s, 0.0)  # (progress, time) when progress last grew by 1 m
        self._detector.reset()
        obs, info = self._observe()
        info["reward_terms"] = dict.fromkeys(
            ("progress", "lateral", "heading", "effort", "collision", "off_route", "goal"), 0.0
        )
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        world = self._world
        if world is None:
            raise RuntimeError("MineNav-v0: call reset() before step()")
        steer, speed = self._check_action(action)
        cfg = self.config
        s_before = self._s
        world.step(steer * self._max_rate, (speed + 1.0) * 0.5 * self._max_speed)
        self._time += self._dt
        obs, info = self._observe()
        task = cfg.task
        collision = world.collided
        success = info["distance_to_goal"] <= task.goal_tolerance and not collision
        off_route = abs(info["lateral_error"]) > task.max_route_deviation
        progress, lateral, heading = self._s - s_before, abs(info["lateral_error"]), abs(info["heading_error"])
        effort, hit, left, goal = steer * steer, float(collision), float(off_route and not collision), float(success)
        w = cfg.reward
        reward = (
            w.progress * progress - w.lateral * lateral - w.heading * heading - w.effort * effort
            - w.collision * hit - w.off_route * left + w.goal * goal
        )  # fmt: skip
        terms = {
            "progress": progress, "lateral": lateral, "heading": heading, "effort": effort,
            "collision": hit, "off_route": left, "goal": goal,
        }  # fmt: skip
        terminated = collision or success or off_route
        if self._s >= self._stall_mark[0] + 1.0:
            self._stall_mark = (self._s, self._time)
        stalled = task.stall_time is not None and self._time - self._stall_mark[1] >= task.stall_time
        truncated = not terminated and (self._time >= self._time_limit - 1e-9 or stalled)
        info["success"] = info["is_success"] = success
        info["off_route"], info["stalled"], info["reward_terms"] = off_route, stalled, terms
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def _check_action(self, action: Any) -> tuple[float, float]:
        if type(action) is np.ndarray and action.shape == (2,) and action.dtype.kind == "f":
            a0, a1 = action.tolist()
            if math.isfinite(a0) and math.isfinite(a1):
                return clamp(a0, -1.0, 1.0), clamp(a1, -1.0, 1.0)
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"MineNav-v0: action must be a numeric array of shape (2,), got {action!r}") from None
        if a.shape != (2,):
            raise ValueError(f"MineNav-v0: action must have shape (2,), got shape {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"MineNav-v0: action must be finite, got {a.tolist()}")
        return float(np.clip(a[0], -1.0, 1.0)), float(np.clip(a[1], -1.0, 1.0))

    # ------------------------------------------------------------------ observation

    def _observe(self) -> tuple[Any, dict[str, Any]]:
        world = self._world
        assert world is not None
        sensed = world.sense(self.np_random, self._s)
        self._last_scan = sensed.ranges
        self._s = s = sensed.progress
        command = world.next_command(s)
        speed = world.speed
        x, y, heading, rear_heading = world.pose
        articulation = heading - rear_heading
        mode = self._mode
        obs: Any
        if mode is not ObservationMode.SCAN:
            edges = np.empty(N_EDGE_OBS, dtype=np.float32)
            edges[:N_FEATURES] = self._detector.features(sensed.ranges, rng=self.np_random)
            # the detector's features lie in [-1, 1] already; np.clip would cost 5 us here
            edges[N_FEATURES] = clamp(speed / self._max_speed, -1.0, 1.0)
            edges[N_FEATURES + 1] = clamp(articulation / self._max_articulation, -1.0, 1.0)
            edges[N_FEATURES + 2 :] = 0.0
            edges[N_FEATURES + 2 + command] = 1.0
            obs = edges
        if mode is not ObservationMode.EDGES:
            scan = sensed.scaled if self._groups is None else np.minimum.reduceat(sensed.scaled, self._groups)
            obs = scan if mode is ObservationMode.SCAN else {"edges": edges, "scan": scan}
        left_d, left_a, right_d, right_a = sensed.true_walls
        info = {
            "lateral_error": sensed.lateral_error,
            "heading_error": sensed.heading_error,
            "progress": s,
            "distance_to_goal": max(0.0, world.route_length - s),
            "collision": world.collided,
            "success": False,
            "is_success": False,
            "off_route": False,
            "stalled": False,
            "true_left_distance": left_d,
            "true_left_angle": left_a,
            "true_right_distance": right_d,
            "true_right_angle": right_a,
            "route_command": int(command),
            "clearance": world.clearance(),
            "speed": speed,
            "articulation": articulation,
            "pose": (x, y, heading),
            "scenario": world.scenario.name,
            "time": self._time,
        }
        return obs, info

    # ------------------------------------------------------------------ helpers for agents and tools

    @property
    def scenario(self) -> Scenario | None:
        """The current scenario (None before the first reset)."""
        return self._world.scenario if self._world else None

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
        for rec in self._detector.last_lines:
            if rec[0] > 0:
                p = np.array([[rec[3], rec[4]], [rec[5], rec[6]]])
                lines.append(
                    np.column_stack([sensor[0] + c * p[:, 0] - s * p[:, 1], sensor[1] + s * p[:, 0] + c * p[:, 1]])
                )
        frame = self._renderer.draw(self._world.snapshot(self._last_scan, lines))
        return frame if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state


__all__ = ["N_EDGE_OBS", "Command", "MineNavEnv"]
