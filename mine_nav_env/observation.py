"""What the agent observes: the observation types (``edges``, ``scan``, ``both``) and their layouts.

Each mode of ``EnvConfig.observation`` is an ``ObservationType`` with ``space`` and ``observe``,
chosen by ``observation_type`` from ``OBSERVATION_TYPES``: a new observation is a new class and an
entry there, not new branches in the env.

The ``edges`` observation's layout is defined once, and every reader indexes it by name:
``EDGE_LAYOUT`` is the detector's features (``detector.FEATURES``) followed by the loader's own
state and the route command. ``obs[EDGE_LAYOUT.left_distance]``, ``obs[EDGE_LAYOUT.command]``.
Since ``MineNav-v2`` the commanded branch follows (``BRANCH_LAYOUT``): the whole observation is
laid out as ``EDGE_BRANCH_LAYOUT``, whose first fields are ``EDGE_LAYOUT``'s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numba
import numpy as np
from gymnasium import spaces

from detector import FEATURES, EdgeTracker, Opening, Side
from detector import openings as O
from mine_nav_common.angles import wrap_angle
from mine_nav_common.layout import Field, Layout

from .sim.geometry import clamp

if TYPE_CHECKING:
    from .config import EnvConfig, ObservationMode

STATE_LAYOUT = Layout(
    [
        Field("speed", -1, 1, "front-axle speed / vehicle.max_speed"),
        Field("articulation", -1, 1, "articulation angle / vehicle.max_articulation"),
        Field("command", 0, 1, "next junction's command, one-hot [left, straight, right]", size=3),
    ]
)
"""The loader's own state and the route command: the end of the ``edges`` observation's first part,
and of the ``scan`` observation with ``scan_state``."""

EDGE_LAYOUT = FEATURES + STATE_LAYOUT
"""The ``edges`` observation (float32) of ``MineNav-v0`` and ``-v1``; detector distances are over ``lidar.range_max``."""

BRANCH_LAYOUT = Layout(
    [
        Field("branch_valid", 0, 1, "1: an opening on the commanded side in view (straight: one ahead)"),
        Field("branch_bearing", -1, 1, "bearing of its mouth's centre / pi"),
        Field("branch_range", 0, 1, "range of its mouth's centre / s"),
        Field("branch_axis", -1, 1, "direction of the branch beyond the mouth / pi"),
        Field("branch_width", 0, 1, "the mouth's width along its wall / s"),
        Field("branch_axis_walls", 0, 1, "1: the axis is the branch's walls'; 0: the mouth's normal"),
        Field("branch_line_bearing", -1, 1, "bearing of where the branch's centre line crosses the mouth / pi"),
        Field("branch_line_range", 0, 1, "range of that point / s (both the mouth's centre's when axis_walls is 0)"),
    ]
)
"""The commanded branch (``detector.find_openings``), relative to the sensor's heading."""

EDGE_BRANCH_LAYOUT = EDGE_LAYOUT + BRANCH_LAYOUT
"""The ``edges`` observation since ``MineNav-v2``: ``EDGE_LAYOUT``, then ``BRANCH_LAYOUT``."""

DETECTOR_PART = slice(0, FEATURES.size)
"""Where the detector's features lie in the ``edges`` observation."""

STATE_PART = slice(FEATURES.size, EDGE_LAYOUT.size)
"""Where ``STATE_LAYOUT`` lies in the ``edges`` observation."""

BRANCH_PART = slice(EDGE_LAYOUT.size, EDGE_BRANCH_LAYOUT.size)
"""Where the commanded branch lies in a v2 ``edges`` observation."""

COMMAND_SIDES = (Side.LEFT, Side.AHEAD, Side.RIGHT)
"""The opening each route command (0 left, 1 straight, 2 right) asks for."""
_COMMAND_CODES = tuple(O.SIDES.index(side) for side in COMMAND_SIDES)  # as O_SIDE codes


def edge_layout(config: EnvConfig) -> Layout:
    """The ``edges`` observation's layout under ``config``."""
    return EDGE_BRANCH_LAYOUT if config.branch else EDGE_LAYOUT


def edge_tracker(config: EnvConfig) -> EdgeTracker:
    """The detector as the env runs it: the lidar's beams, the detector and tracking configs, the
    heading gate starting at the front body's heading in the sensor frame."""
    lidar = config.lidar
    return EdgeTracker(
        lidar.angles,
        config.detector,
        config.tracking,
        heading=-math.radians(lidar.mount_heading_deg),
        openings=config.openings,
    )


def commanded_opening(openings: Sequence[Opening], command: int) -> Opening | None:
    """The nearest opening on the side the route command asks for (``COMMAND_SIDES``), or None."""
    side = COMMAND_SIDES[command]
    return next((o for o in openings if o.side is side), None)


@numba.njit(cache=True)
def _record_axis(o: np.ndarray) -> tuple[float, bool]:
    if o[O.O_WALLS] > 0.0:
        return o[O.O_AXIS], True
    x0, y0, x1, y1 = o[O.O_AX], o[O.O_AY], o[O.O_BX], o[O.O_BY]
    nx, ny = y0 - y1, x1 - x0
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)  # the mouth's centre
    if nx * cx + ny * cy < 0.0:
        nx, ny = -nx, -ny
    return math.atan2(ny, nx), False


def branch_axis(opening: Opening) -> tuple[float, bool]:
    """(direction, from the branch's walls) of the branch beyond ``opening``: its walls' axis when
    they are in view, else the mouth's normal pointing away from the sensor, rad in its frame.

    The normal stands in for the detector's free-space axis, which points along the beams through
    the mouth rather than along an oblique branch.
    """
    return _record_axis(O.opening_record(opening))


@numba.njit(cache=True)
def branch_kernel(records: np.ndarray, side: int, heading: float, range_scale: float, out: np.ndarray) -> None:
    """Write ``BRANCH_LAYOUT``'s values for the first (nearest) of the ``O_*`` opening ``records``
    on ``side`` (an ``O_SIDE`` code; none: all zeros) into ``out``.

    ``heading``: the sensor's forward direction in the scan frame, rad; angles are relative to it.
    """
    for i in range(records.shape[0]):
        o = records[i]
        if o[O.O_SIDE] != side:
            continue
        axis, walls = _record_axis(o)
        x, y = o[O.O_CROSS_X], o[O.O_CROSS_Y]
        out[0] = 1.0
        out[1] = wrap_angle(o[O.O_BEARING] - heading) / math.pi
        out[2] = min(o[O.O_RANGE] / range_scale, 1.0)
        out[3] = wrap_angle(axis - heading) / math.pi
        out[4] = min(o[O.O_WIDTH] / range_scale, 1.0)
        out[5] = 1.0 if walls else 0.0
        out[6] = wrap_angle(math.atan2(y, x) - heading) / math.pi
        out[7] = min(math.hypot(x, y) / range_scale, 1.0)
        return
    out[:] = 0.0


def branch_features(opening: Opening | None, heading: float, range_scale: float, out: np.ndarray) -> None:
    """Write ``BRANCH_LAYOUT``'s values for ``opening`` (None: not in view, all zeros) into ``out``
    (``branch_kernel`` on its record)."""
    if opening is None:
        out[:] = 0.0
        return
    record = O.opening_record(opening)
    branch_kernel(record[None], int(record[O.O_SIDE]), heading, range_scale, out)


class Reading(NamedTuple):
    """What one observation is made of: the scan and the loader's own state at this step."""

    ranges: np.ndarray
    """The lidar scan, m."""
    scaled: np.ndarray
    """The same over ``lidar.range_max``, float32."""
    speed: float
    """Front-axle speed, m/s."""
    articulation: float
    """Articulation angle, rad."""
    command: int
    """The next junction's command (0 left, 1 straight, 2 right)."""


class ObservationType:
    """One observation mode: its ``space``, and ``observe`` for each step's ``Reading``.

    ``reset`` clears what it carries from step to step (the detector's heading gate) at each
    episode's start; ``edge_lines`` are the detector's lines of the last observation, for drawing.
    """

    def __init__(self, config: EnvConfig) -> None:
        self.config = config
        self._max_speed = config.vehicle.max_speed
        self._max_articulation = config.vehicle.max_articulation

    @property
    def space(self) -> spaces.Space:
        raise NotImplementedError

    def reset(self) -> None:
        """A new episode starts."""

    def observe(self, reading: Reading, rng: np.random.Generator) -> Any:
        raise NotImplementedError

    def edge_lines(self) -> np.ndarray:
        """The detector's line records of the last observation (``EdgeTracker.last_lines``; none here)."""
        return np.zeros((0, 7))

    def write_state(self, state: np.ndarray, reading: Reading) -> None:
        """Write ``STATE_LAYOUT``'s values into ``state`` (a view of the observation)."""
        # np.clip would be slower than these two clamps
        state[STATE_LAYOUT.speed] = clamp(reading.speed / self._max_speed, -1.0, 1.0)
        state[STATE_LAYOUT.articulation] = clamp(reading.articulation / self._max_articulation, -1.0, 1.0)
        state[STATE_LAYOUT.command] = 0.0
        state[STATE_LAYOUT.command.start + reading.command] = 1.0


class EdgesObservation(ObservationType):
    """``edges``: the detector's features, the loader's state and, with ``branch``, the commanded branch."""

    def __init__(self, config: EnvConfig) -> None:
        super().__init__(config)
        self.detector = edge_tracker(config)
        self._n = edge_layout(config).size
        self._range_max = config.lidar.range_max
        self._space = spaces.Box(-1.0, 1.0, (self._n,), np.float32)

    @property
    def space(self) -> spaces.Box:
        return self._space

    def reset(self) -> None:
        self.detector.reset()

    def observe(self, reading: Reading, rng: np.random.Generator) -> np.ndarray:
        edges = np.empty(self._n, dtype=np.float32)
        if self.config.branch:
            records = self.detector.openings(reading.ranges, rng=rng)
            edges[DETECTOR_PART] = self.detector.last_features
            side = _COMMAND_CODES[reading.command]
            branch_kernel(records, side, self.detector.heading, self._range_max, edges[BRANCH_PART])
        else:
            edges[DETECTOR_PART] = self.detector.features(reading.ranges, rng=rng)
        self.write_state(edges[STATE_PART], reading)
        return edges

    def edge_lines(self) -> np.ndarray:
        return self.detector.last_lines


class ScanObservation(ObservationType):
    """``scan``: the ranges over ``lidar.range_max`` (``scan_beams``: the minimum over each group of
    beams), then with ``scan_state`` the loader's state (``STATE_LAYOUT``)."""

    def __init__(self, config: EnvConfig) -> None:
        super().__init__(config)
        n_beams = config.lidar.n_beams
        self._n = config.scan_beams or n_beams
        self._groups = None if self._n == n_beams else np.linspace(0, n_beams, self._n + 1).astype(np.int64)[:-1]
        self._space = spaces.Box(0.0, 1.0, (self._n,), np.float32)
        if config.scan_state:
            low = np.concatenate([np.zeros(self._n), [f.low for f in STATE_LAYOUT.fields for _ in range(f.size)]])
            self._space = spaces.Box(low.astype(np.float32), np.float32(1.0), dtype=np.float32)

    @property
    def space(self) -> spaces.Box:
        return self._space

    def observe(self, reading: Reading, rng: np.random.Generator) -> np.ndarray:
        scan = reading.scaled if self._groups is None else np.minimum.reduceat(reading.scaled, self._groups)
        if self.config.scan_state:
            ranges, scan = scan, np.empty(self._n + STATE_LAYOUT.size, dtype=np.float32)
            scan[: self._n] = ranges
            self.write_state(scan[self._n :], reading)
        return scan


class BothObservation(ObservationType):
    """``both``: ``Dict(edges=..., scan=...)``, each as its own mode gives it (the edges first)."""

    def __init__(self, config: EnvConfig) -> None:
        super().__init__(config)
        self.edges, self.scan = EdgesObservation(config), ScanObservation(config)
        self._space = spaces.Dict({"edges": self.edges.space, "scan": self.scan.space})

    @property
    def space(self) -> spaces.Dict:
        return self._space

    def reset(self) -> None:
        self.edges.reset()

    def observe(self, reading: Reading, rng: np.random.Generator) -> dict[str, np.ndarray]:
        return {"edges": self.edges.observe(reading, rng), "scan": self.scan.observe(reading, rng)}

    def edge_lines(self) -> np.ndarray:
        return self.edges.edge_lines()


OBSERVATION_TYPES: dict[str, type[ObservationType]] = {
    "edges": EdgesObservation,
    "scan": ScanObservation,
    "both": BothObservation,
}
"""The observation type of each ``ObservationMode`` value."""


def observation_type(config: EnvConfig, mode: ObservationMode | str | None = None) -> ObservationType:
    """The observation type of ``mode`` (default: ``config.observation``) under ``config``."""
    return OBSERVATION_TYPES[str(mode or config.observation)](config)


__all__ = [
    "BRANCH_LAYOUT",
    "BRANCH_PART",
    "COMMAND_SIDES",
    "DETECTOR_PART",
    "EDGE_BRANCH_LAYOUT",
    "EDGE_LAYOUT",
    "OBSERVATION_TYPES",
    "STATE_LAYOUT",
    "STATE_PART",
    "BothObservation",
    "EdgesObservation",
    "ObservationType",
    "Reading",
    "ScanObservation",
    "branch_axis",
    "branch_features",
    "branch_kernel",
    "commanded_opening",
    "edge_layout",
    "edge_tracker",
    "observation_type",
]
