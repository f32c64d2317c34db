"""Roadway scenarios as data: wall polylines, a route with junction commands, a start pose.

``Scenario`` is what the simulator drives on, whether a family generated it (``generator``) or a
file described it (``scenario_io``); ``ScenarioError`` is what an invalid one raises.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np

from mine_nav_common.options import in_range, positive

from .geometry import polylines_to_segments, resample


class Command(IntEnum):
    """The branch to take at a junction."""

    LEFT = 0
    STRAIGHT = 1
    RIGHT = 2


@dataclass(frozen=True)
class Roughness:
    """Spatially correlated wall roughness: Gaussian offsets along the wall normal."""

    sigma: float = 0.05
    """Standard deviation of the offset, m (0-0.3)."""
    correlation_length: float = 1.0
    """Correlation length of the offsets along the wall, m."""
    seed: int = 0
    """Seed of the offsets, so a scenario's walls are reproducible."""

    def __post_init__(self) -> None:
        in_range(self, "sigma", 0.0, 0.3)
        positive(self, "correlation_length")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ValueError(f"Roughness.seed must be a non-negative integer, got {self.seed!r}")


@dataclass(frozen=True)
class Mouth:
    """Where a branch leaves a drift, in the world frame: the stretch of the drift's wall it cuts out."""

    centre: tuple[float, float]
    """The middle of the gap in the drift's wall line, m (where the branch axis crosses that line
    when the gap is not measured, ``Branch.mouth``)."""
    width: float
    """Length of the gap along the drift's wall, m (unmeasured: the branch width / |sin| of its
    angle to the drift)."""
    axis: float
    """Direction of the branch, away from the drift, rad."""
    branch_width: float
    """Width of the branch across its axis, m."""
    taken: bool
    """The route turns into this branch."""


@dataclass(frozen=True)
class Branch:
    """A branch leaving a junction (world frame)."""

    angle: float
    """Its axis direction relative to the drift's heading, rad, left positive (0 and pi excluded)."""
    width: float
    """Its width, m."""
    taken: bool = False
    """The route turns into it."""
    mouth: tuple[float, float] | None = None
    """The gap the walls actually leave in the drift's wall line on the branch's side, as distances
    along the drift from the junction's centre, m (bells and widened corners included); None:
    the branch's own width (``Junction.mouths``)."""

    @property
    def side(self) -> float:
        """+1 for a branch to the left of the drift, -1 to the right."""
        return 1.0 if math.sin(self.angle) > 0 else -1.0

    def crossing(self, drift_width: float) -> float:
        """How far along the drift from the junction's centre its axis meets the drift's wall line, m."""
        return self.side * 0.5 * drift_width / math.tan(self.angle)


@dataclass(frozen=True)
class Junction:
    """A junction on the route: arc length of its centre along the route (m), the command, and
    (when known, as for generated roadways) its geometry."""

    s: float
    command: Command
    centre: tuple[float, float] | None = None
    """Where the branch axes cross the drift's centre line, m."""
    heading: float | None = None
    """The drift's direction at the junction, rad."""
    width: float | None = None
    """The drift's width, m."""
    branches: tuple[Branch, ...] = ()

    def mouths(self) -> tuple[Mouth, ...]:
        """Each branch's mouth (none without the geometry)."""
        if self.centre is None or self.heading is None or self.width is None:
            return ()
        out = []
        for b in self.branches:
            axis = self.heading + b.angle
            if b.mouth is None:  # the branch's own width, centred where its axis meets the wall line
                along, width = b.crossing(self.width), b.width / abs(math.sin(b.angle))
            else:
                along, width = 0.5 * (b.mouth[0] + b.mouth[1]), b.mouth[1] - b.mouth[0]
            out.append(Mouth(self.point(along, b.side * 0.5 * self.width), width, axis, b.width, b.taken))
        return tuple(out)

    def point(self, along: float, lateral: float) -> tuple[float, float]:
        """The world point ``along`` m past the junction's centre along the drift and ``lateral`` m
        to its left (needs ``centre`` and ``heading``)."""
        assert self.centre is not None and self.heading is not None
        c, s = math.cos(self.heading), math.sin(self.heading)
        return self.centre[0] + c * along - s * lateral, self.centre[1] + s * along + c * lateral


@dataclass(frozen=True, eq=False)
class Scenario:
    """A roadway: nominal wall polylines, route, start pose, junction commands, roughness."""

    walls: tuple[np.ndarray, ...]
    """Wall polylines, each (n, 2) in metres (nominal, before roughness)."""
    route: np.ndarray
    """Centreline waypoints from start to goal, (m, 2) in metres."""
    start: tuple[float, float, float]
    """Start pose of the articulation joint: x (m), y (m), heading (rad)."""
    junctions: tuple[Junction, ...] = ()
    roughness: Roughness | None = None
    name: str = "scenario"
    width: float | None = None
    """Design width of the roadway, m (None: unknown)."""

    def mouths(self) -> tuple[Mouth, ...]:
        """The branch mouths of every junction whose geometry is known (world frame)."""
        return tuple(m for j in self.junctions for m in j.mouths())

    def wall_segments(self, rough: bool = True) -> np.ndarray:
        """Wall segments (m, 4): with roughness applied (what the lidar and the physics see) or nominal."""
        walls = self.walls
        if rough and self.roughness is not None and self.roughness.sigma > 0:
            walls = roughen(walls, self.roughness)
        return polylines_to_segments(list(walls))

    def to_dict(self) -> dict[str, Any]:
        """The file schema as plain data."""
        out: dict[str, Any] = {
            "name": self.name,
            "walls": [np.round(w, 6).tolist() for w in self.walls],
            "route": np.round(self.route, 6).tolist(),
            "start": {"x": self.start[0], "y": self.start[1], "heading_deg": math.degrees(self.start[2])},
        }
        if self.roughness is not None:
            r = self.roughness
            out["roughness"] = {"sigma": r.sigma, "correlation_length": r.correlation_length, "seed": r.seed}
        if self.junctions:
            out["junctions"] = [{"s": j.s, "command": j.command.name.lower()} for j in self.junctions]
        if self.width is not None:
            out["width"] = self.width
        return out


def roughen(walls: tuple[np.ndarray, ...], roughness: Roughness) -> tuple[np.ndarray, ...]:
    """Offset each wall along its normal by correlated Gaussian noise drawn from ``roughness.seed``."""
    rng = np.random.default_rng(roughness.seed)
    spacing = min(0.5, roughness.correlation_length / 2.0)
    half = max(1, round(2.0 * roughness.correlation_length / spacing))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) * spacing / roughness.correlation_length) ** 2)
    kernel_norm = math.sqrt((kernel**2).sum())
    out = []
    for wall in walls:
        pts = resample(wall, spacing)
        n = len(pts)
        white = rng.standard_normal(n + 2 * half)
        noise = np.convolve(white, kernel, mode="valid")[:n] / kernel_norm
        tangent = np.gradient(pts, axis=0)
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
        normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
        rough = pts + (roughness.sigma * noise)[:, None] * normal
        if np.allclose(wall[0], wall[-1]):
            rough[-1] = rough[0]
        out.append(rough)
    return tuple(out)


class ScenarioError(ValueError):
    """A scenario file or definition is invalid: names the file, the field and what is wrong.

    ``field`` is the offending field (None for the file as a whole); for a loader footprint that
    meets a wall, ``wall`` is that wall segment (x1, y1, x2, y2) and ``pose`` the joint pose
    (x, y, heading) checked, so that a viewer can draw them.
    """

    def __init__(
        self,
        message: str,
        field: str | None = None,
        wall: tuple[float, float, float, float] | None = None,
        pose: tuple[float, float, float] | None = None,
    ) -> None:
        super().__init__(message)
        self.field, self.wall, self.pose = field, wall, pose
