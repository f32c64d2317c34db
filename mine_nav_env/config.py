"""Configuration of ``MineNav``: one frozen dataclass per concern, composed in ``EnvConfig``, and
the defaults that each env version changes (``VERSIONS``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from detector import DetectorConfig, OpeningsConfig, TrackingConfig
from mine_nav_common.options import build, enum_value, in_range, positive

from .sim.generator import RoadwayConfig, Span, draw, span
from .sim.lidar import LidarConfig
from .sim.vehicle import VehicleConfig
from .sim.world import PhysicsConfig


class StartNoise(StrEnum):
    """How ``reset`` perturbs the start pose."""

    UNIFORM = "uniform"
    """Uniform in +- the configured offsets, whatever the walls (``MineNav-v0``)."""
    CLEAR = "clear"
    """The same draw, scaled down until the loader's footprint keeps ``start_clearance`` from
    every wall (or to the exact start, which scenario validation keeps clear of contact)."""


class Steering(StrEnum):
    """What action 0 commands."""

    RATE = "rate"
    """The articulation rate, times ``vehicle.max_articulation_rate_deg`` (the default)."""
    ANGLE = "angle"
    """The articulation angle, times ``vehicle.max_articulation_deg``: the joint turns towards it
    at the rate that reaches it within the control period, up to the rate limit."""


class ObservationMode(StrEnum):
    """What the agent observes."""

    EDGES = "edges"
    SCAN = "scan"
    BOTH = "both"


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the named reward terms (reward = sum of weight * term)."""

    progress: float = 1.0
    """Per metre of progress along the route."""
    lateral: float = 0.1
    """Per metre of lateral deviation from the centreline, each step (a penalty)."""
    heading: float = 0.1
    """Per radian of heading error against the route, each step (a penalty)."""
    effort: float = 0.02
    """Per unit of squared articulation-rate command (normalised), each step (a penalty)."""
    collision: float = 20.0
    """Once, on contact with a wall (a penalty)."""
    off_route: float = 20.0
    """Once, on leaving the roadway (a penalty)."""
    stall: float = 0.0
    """Once, on the stall truncation (``task.stall_time``; a penalty, 0 by default): without it
    stopping costs a policy only the lateral and heading terms, far less than a collision."""
    goal: float = 20.0
    """Once, on reaching the goal (a bonus)."""

    def __post_init__(self) -> None:
        positive(self, *[f.name for f in dataclasses.fields(self)], allow_zero=True)


@dataclass(frozen=True)
class TaskConfig:
    """Episode rules."""

    goal_tolerance: float = 3.0
    """The goal is reached within this distance of the route's end (along the route), m."""
    max_route_deviation: float = 8.0
    """Farther than this from the route (articulation joint) counts as leaving the roadway, m."""
    time_limit: float | None = None
    """Episode time limit, s; None: 20 s + 3 x route length / top speed."""
    stall_time: float | None = 15.0
    """Truncate when progress has grown by less than 1 m in this long, s (None: never)."""
    start_lateral_noise: float = 0.4
    """Start pose randomisation: uniform lateral offset in +- this, m (0: exact start)."""
    start_heading_noise_deg: float = 5.0
    """Start pose randomisation: uniform heading offset in +- this, deg."""
    start_noise: StartNoise = StartNoise.CLEAR
    """'clear': the start perturbation stays within the footprint's clearance; 'uniform': it
    ignores the walls (``MineNav-v0``)."""
    start_clearance: float = 0.35
    """With ``start_noise='clear'``: the least distance from both bodies' rectangles to a wall line
    that a perturbed start keeps, m (v0-v3: 0.2; since v4 drifts may be 4 m wide, where a start
    0.2 m from a wall and turned towards it leaves no room for the first correction)."""
    start_along_route: float = 0.0
    """Probability (0-1) that ``reset`` starts the loader at rest at a point drawn uniformly along
    the route (both bodies in line with it) instead of at the route's start: a training
    curriculum that puts more junction turns into each step; 0 (no start moves) in every version."""

    def __post_init__(self) -> None:
        positive(self, "goal_tolerance", "max_route_deviation")
        positive(self, "start_lateral_noise", "start_heading_noise_deg", allow_zero=True)
        positive(self, "start_clearance")
        in_range(self, "start_along_route", 0.0, 1.0)
        object.__setattr__(self, "start_noise", enum_value(StartNoise, self.start_noise, "TaskConfig.start_noise"))
        if self.time_limit is not None:
            positive(self, "time_limit")
        if self.stall_time is not None:
            positive(self, "stall_time")


@dataclass(frozen=True)
class LidarNoiseConfig:
    """Domain randomisation of the lidar's noise: each ``reset`` draws the episode's noise from these
    ranges (``[lo, hi]``, or a value), for training a policy that holds up on other scanners and
    in dust. None, the default for each: the ``lidar`` config's own value, drawing nothing."""

    range_sigma: Span | None = None
    """Gaussian range noise (1 sigma), m, within [0, 0.2] (the presets: 0.008-0.03)."""
    dropout_prob: Span | None = None
    """Probability that a beam reports no return, within [0, 0.5]."""
    dust_prob: Span | None = None
    """Probability that a beam returns from dust, within [0, 0.5]."""

    def __post_init__(self) -> None:
        for name, hi in (("range_sigma", 0.2), ("dropout_prob", 0.5), ("dust_prob", 0.5)):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, span(self, name, 0.0, hi))

    def __bool__(self) -> bool:
        return any(v is not None for v in (self.range_sigma, self.dropout_prob, self.dust_prob))

    def draw(self, lidar: LidarConfig, rng: np.random.Generator) -> tuple[float, float, float]:
        """The episode's (range_sigma, dust_prob, dropout_prob): each drawn, or the lidar's own."""
        own = {"range_sigma": lidar.range_sigma, "dust_prob": lidar.dust_prob, "dropout_prob": lidar.dropout_prob}
        sigma, dust, dropout = (own[k] if getattr(self, k) is None else draw(rng, getattr(self, k)) for k in own)
        return sigma, dust, dropout


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines a ``MineNav`` instance (the newest version's defaults; see ``VERSIONS``)."""

    observation: ObservationMode = ObservationMode.EDGES
    """'edges', 'scan' or 'both'."""
    scan_beams: int | None = None
    """Decimate the 'scan' observation to this many beams (min over each group); None: all."""
    scan_state: bool = False
    """The 'scan' observation ends with the loader's speed, articulation and route command
    (``STATE_LAYOUT``, as in 'edges'): without it a scan-only policy knows neither its speed nor
    which branch to take."""
    branch: bool = True
    """The 'edges' observation carries the commanded branch (``BRANCH_LAYOUT``, since v2)."""
    steering: Steering = Steering.RATE
    """What action 0 commands: 'rate' (the articulation rate) or 'angle' (the articulation angle)."""
    steering_time_constant: float | None = None
    """With ``steering='angle'``: the joint turns towards the commanded angle at the rate
    (command - angle) / this, within the rate limit, s (a proportional valve); None: the rate that
    gets there in one control period (``physics.dt``), so any command more than a period's travel
    away drives the joint at its limit."""
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    lidar: LidarConfig = field(default_factory=LidarConfig)
    lidar_noise: LidarNoiseConfig = field(default_factory=LidarNoiseConfig)
    """Per-episode lidar noise (domain randomisation; off by default)."""
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    """How the detector's heading gate follows the roadway from step to step (``edges``)."""
    openings: OpeningsConfig = field(default_factory=OpeningsConfig)
    """How the detector finds openings, for the commanded branch (``branch``); each version fills it
    with its own settings (``VERSIONS``: ``V2_OPENINGS`` to v2, ``V3_OPENINGS`` since)."""
    roadway: RoadwayConfig = field(default_factory=RoadwayConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    task: TaskConfig = field(default_factory=TaskConfig)

    def __post_init__(self) -> None:
        object.__setattr__(self, "observation", enum_value(ObservationMode, self.observation, "observation"))
        object.__setattr__(self, "steering", enum_value(Steering, self.steering, "steering"))
        if self.steering_time_constant is not None:
            if self.steering is not Steering.ANGLE:
                raise ValueError("steering_time_constant is for steering='angle'")
            positive(self, "steering_time_constant")
        for name in ("branch", "scan_state"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.scan_beams is not None:
            n = self.lidar.n_beams
            if (
                not isinstance(self.scan_beams, int)
                or isinstance(self.scan_beams, bool)
                or not 1 <= self.scan_beams <= n
            ):
                raise ValueError(f"scan_beams must be an integer in [1, {n}] or None, got {self.scan_beams!r}")

    @classmethod
    def from_options(cls, options: Mapping[str, Any] | None = None, version: int | None = None) -> EnvConfig:
        """Build from a nested mapping: top-level fields, and sub-mappings for each concern.

        ``version``: the env version whose defaults fill what ``options`` leaves out (a concern
        given as a dataclass is taken whole); None, the newest.
        """
        options = dict(options or {})
        _check_names(options, f"{env_id(version)}: ")
        for concern, defaults in VERSIONS[check_version(version)].items():
            given = options.get(concern, {})
            if not isinstance(defaults, Mapping):  # a plain field
                options.setdefault(concern, defaults)
            elif isinstance(given, Mapping):
                options[concern] = {**defaults, **given}
        kinds = {
            f.name: f.default_factory for f in dataclasses.fields(cls) if f.default_factory is not dataclasses.MISSING
        }
        for name, factory in kinds.items():
            if name in options:
                options[name] = build(factory, options[name], name)  # type: ignore[arg-type]
        return cls(**options)

    def with_options(self, options: Mapping[str, Any]) -> EnvConfig:
        """This config with ``options``: top-level fields, and concerns as mappings of the fields
        to change (the others kept) or as dataclasses; unknown names raise with the valid ones."""
        _check_names(options)
        return dataclasses.replace(self, **{k: _merged(getattr(self, k), v) for k, v in options.items()})


def _check_names(options: Mapping[str, Any], prefix: str = "") -> None:
    """Raise unless every name in ``options`` is an ``EnvConfig`` field, listing the valid ones."""
    names = [f.name for f in dataclasses.fields(EnvConfig)]
    unknown = sorted(set(options) - set(names))
    if unknown:
        raise ValueError(f"{prefix}unknown option(s) {unknown}; valid options: {names}")


def _merged(current: Any, given: Any) -> Any:
    """A concern's new value: a mapping updates the current dataclass's fields, else taken as it is."""
    if dataclasses.is_dataclass(current) and isinstance(given, Mapping):
        return build(type(current), {**dataclasses.asdict(current), **given})
    return given


def default_time_limit(route_length: float, max_speed: float) -> float:
    """20 s plus three times the route length at top speed, s."""
    return 20.0 + 3.0 * route_length / max_speed


LATEST_VERSION = 5
"""The newest env version: ``MineNav-v5``."""

V2_OPENINGS: dict[str, Any] = {
    "end_fit_length": 0.0,
    "min_depth": 0.0,
    "max_range": 20.0,
    "through_margin": 0.5,
    "corner_slack": 1.5,
    "min_line_length": 1.5,
    "min_line_distance": 1.0,
    "merge_distance": 1.5,
    "grazing_slope": 2.0,
    "axis_min_share": 0.6,
    "resume_margin": 0.0,
}
"""The openings finder as ``MineNav-v2`` was built and its models trained with. The detector's
defaults have found fewer false openings since, but they lose the hand-made slashed crosscuts'
branch walls (README), so ``MineNav-v3`` keeps these settings but for ``axis_min_share``."""

V3_OPENINGS: dict[str, Any] = {**V2_OPENINGS, "axis_min_share": 0.3}
"""``MineNav-v3``'s (and later versions') openings finder: v2's, with a T's wall across the heading taken
as the branch wall (``axis_min_share`` 0.3, the detector's default)."""

V3_ROADWAYS: dict[str, Any] = {
    "width": 5.0,
    "roughness": 0.05,
    "lead": 0.0,
    "branch_width_ratio": 1.0,
    "square_jitter_deg": 0.0,
    "turn_radius": 1.0,
    "min_turn_radius": 0.0,
    "curve_radius": (8.0, 15.0),
    "curve_angle": (30.0, 120.0),
    "turn_widening": 2.0,
    "widening_share": 1.0,
    "bell": 1.0,
    "corner_radius": 0.0,
    "slash": 0.0,
    "fit_clearance": None,
    "mixed_pieces": "paper",
    "piece_gap": 5.0,
    "branch_length": 15.0,
}
"""The generator as ``MineNav-v1`` to ``-v3`` lay their roadways: one width, junction turns mined out
along the turn with a bell, no corner cut back, mixed roadways of the paper's pieces."""

VERSIONS: dict[int, dict[str, Any]] = {
    0: {
        "branch": False,
        "physics": {"exact_placement": False},
        "task": {"start_noise": StartNoise.UNIFORM, "start_clearance": 0.2},
        "roadway": {**V3_ROADWAYS, "exit_widening": 0.0, "design_width_after_junction": False},
        "openings": V2_OPENINGS,
    },
    1: {"branch": False, "openings": V2_OPENINGS, "roadway": V3_ROADWAYS, "task": {"start_clearance": 0.2}},
    2: {"openings": V2_OPENINGS, "roadway": V3_ROADWAYS, "task": {"start_clearance": 0.2}},
    3: {"openings": V3_OPENINGS, "roadway": V3_ROADWAYS, "task": {"start_clearance": 0.2}},
    4: {"openings": V3_OPENINGS, "roadway": {"branch_length": 15.0}},
    5: {"openings": V3_OPENINGS},
}
"""Each env version's defaults where they differ from the dataclasses' (which are the newest's,
but for ``openings``, whose dataclass is the detector's): a field's value, or a concern's
mapping of field values."""


def roadway_config(version: int | None = None, **fields: Any) -> RoadwayConfig:
    """The generator's settings of an env version (None: the newest), with ``fields`` over them."""
    return EnvConfig.from_options({"roadway": fields}, version).roadway


def check_version(version: int | None) -> int:
    """``version``, or the newest for None; raises on an unknown one, with the valid ones."""
    if version is None:
        return LATEST_VERSION
    if version not in VERSIONS or isinstance(version, bool):
        raise ValueError(f"version: {version!r} is not an env version; valid versions: {sorted(VERSIONS)}")
    return version


def env_id(version: int | None = None) -> str:
    """The Gymnasium ID of an env version (the newest for None), e.g. ``MineNav-v1``."""
    return f"MineNav-v{check_version(version)}"
