"""The roadway generator: twelve families of mine roadways, laid reproducibly from a generator.

``generate(family, rng, config)`` lays a ``Scenario`` of a ``Family`` with a turtle (``_Builder``)
that collects the roadway's area as polygons; ``RoadwayConfig`` holds the parameters. A new family
is a ``Family`` member and an entry in ``LAYOUTS``. The module is long because each family's layout
function sits beside the pieces it shares with the others (bends, junction mouths, widenings); split
by family, every file would import most of the rest.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum

import numba
import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import unary_union

from mine_nav_common.options import build, enum_value, in_range, positive

from .contact import ContactModel
from .geometry import cumulative_length, polylines_to_segments, resample
from .scenario import Branch, Command, Junction, Roughness, Scenario
from .vehicle import VehicleConfig


class Family(StrEnum):
    """Built-in scenario families: the paper's six scenes, ``mixed`` for training, and layouts of
    real mines the paper's scenes leave out."""

    STRAIGHT = "straight"
    TURN = "turn"
    INTERSECTION = "intersection"
    MULTI_INTERSECTION = "multi_intersection"
    IRREGULAR_INTERSECTION = "irregular_intersection"
    STOPE = "stope"
    MIXED = "mixed"
    Y_JUNCTION = "y_junction"
    """One branch at 30-150 deg on either side, no bell: the walls meet the branch's at sharp corners."""
    SLASHED_CROSSCUT = "slashed_crosscut"
    """A 90 deg crosscut or side junction whose corners are slashed (chamfered) by 0-8 m."""
    NARROW_ROUGH = "narrow_rough"
    """A 4.0-4.5 m drift with rough walls (sigma 0.1-0.2 m) and a gentle bend (10-30 deg on 20-30 m)."""
    S_BEND = "s_bend"
    """Reverse curves: a bend one way, a short straight, a bend the other way."""
    CLOSE_JUNCTIONS = "close_junctions"
    """Two to four junctions 15-30 m apart, centre to centre (two turns in a row 25-30 m)."""


Span = float | tuple[float, float]
"""A value, or a (lo, hi) range from which each roadway (or each junction) draws one uniformly."""


class MixedPieces(StrEnum):
    """What ``mixed`` roadways are made of."""

    PAPER = "paper"
    """Straights, turns, intersections, irregular intersections and stopes (``MineNav-v0`` to ``-v3``)."""
    ALL = "all"
    """Those, and the real-mine layouts' pieces: Y-junctions, slashed crosscuts, S-bends and
    closely spaced junctions, in any order and spacing (``piece_gap``)."""


@dataclass(frozen=True)
class RoadwayConfig:
    """Parameters of the generated families (the newest env version's; older versions pin theirs,
    ``mine_nav_env.config.VERSIONS``). A field typed ``Span`` takes a value or a ``[lo, hi]`` range,
    drawn per roadway or per junction as its doc says; a value draws nothing."""

    width: Span = (4.0, 7.0)
    """Roadway design width, m, within [4, 7]; drawn per roadway (v0-v3: 5)."""
    random_width: bool = False
    """Draw the width uniformly in [4, 7] m per roadway whatever ``width`` says (the option before
    ``width`` took a range)."""
    roughness: Span = (0.0, 0.15)
    """Wall roughness sigma, m, within [0, 0.3]; drawn per roadway (v0-v3: 0.05)."""
    correlation_length: float = 1.0
    """Roughness correlation length along the wall, m."""
    straight_length: tuple[float, float] = (50.0, 90.0)
    """Length range of the straight family and of straight pieces, m."""
    lead: Span = (0.0, 30.0)
    """Extra straight laid before each roadway's first piece, m; drawn per roadway (v0-v3: 0, so
    the first junction lies about 20 m from the start)."""
    branch_length: Span = (15.0, 40.0)
    """Length of each arm the route does not take (a side branch, or the drift beyond a turn) past
    the junction's centre, m, within [5, 100]; drawn per arm (v0-v4: 15, a dead end that a lidar
    of 20 m range sees from the junction)."""
    branch_width_ratio: Span = (0.8, 1.25)
    """The width of a square junction's branches over the drift's (within [4, 7] m), drawn per
    branch (v0-v3: 1; the Y-junction and irregular families draw their own)."""
    square_jitter_deg: float = 15.0
    """The branches of square junctions (intersections, slashed crosscuts, close junctions) leave at
    90 deg plus a uniform draw within +- this, deg (v0-v3: 0)."""
    turn_radius: Span = (1.0, 2.5)
    """The route's arc through a junction turn, times the drift's width; drawn per junction
    (v0-v3: 1)."""
    min_turn_radius: float = 6.0
    """... and at least this, m (v0-v3: 0): the loader turns on 5.1 m at 40 deg of articulation, and
    an oracle pursuing a tighter route cuts the inside corner."""
    curve_radius: Span = (7.0, 25.0)
    """The radius of the turn family's and the S-bends' curves, m; drawn per curve (v0-v3: 8-15)."""
    curve_angle: Span = (20.0, 135.0)
    """The turn family's curve angle, deg, to either side; drawn per curve (v0-v3: 30-120)."""
    turn_widening: Span = (0.5, 2.0)
    """Where the route turns at a junction mined out along the turn (``widening_share``), the
    roadway is this much wider on both sides along the turn, m; drawn per junction (v0-v3: 2, so
    that a 10 m loader can make any turn)."""
    widening_share: float = 0.3
    """The share of junction turns mined out wider along the turn, 0-1 (v0-v3: 1); the others turn
    within the branch's own width and the junction's corners: a policy trained on widened turns
    alone cut every corner and met the walls of junctions that are not."""
    exit_widening: float = 6.0
    """... and that widening goes on this far into the branch beyond the turn, m. The loader's
    front body (4.6 m ahead of the joint) leaves the turn with some heading error: in a 4 m branch
    it touches the wall unless the widening continues (6 m is enough; README, drivability). 0 in
    ``MineNav-v0``."""
    bell: float = 0.4
    """The probability that a junction turn of the paper's families has a mined-out bell rounding its
    inside corners, 0-1 (v0-v3: 1)."""
    corner_radius: Span = (0.0, 6.0)
    """Every junction's rock corners are cut back to this radius (the drift's and branches' walls
    meet on an arc), m; drawn per junction (v0-v3: 0, sharp)."""
    slash: Span = 0.0
    """Every junction's corners are slashed: cut off by a triangle with legs this long along both
    walls, m; drawn per junction (the slashed-crosscut family draws its own, 0-8 m)."""
    fit_clearance: float | None = 0.4
    """Redraw a roadway unless a loader centred on the route, each body along the route at its own
    centre, keeps this far from the rough walls all along it, m (v0-v3: None, which checks the
    narrow rough drifts alone, at 0.45 m): narrow drifts with square corners do not let a 10.5 m
    loader turn."""
    fit_yaw_deg: float = 4.0
    """With ``fit_clearance``: near a junction turn the loader turned this far either way about the
    joint must keep a quarter of that clearance as well, deg (0: not checked)."""
    mixed_pieces: MixedPieces = MixedPieces.ALL
    """What ``mixed`` roadways are made of (v0-v3: 'paper')."""
    piece_gap: Span = (3.0, 20.0)
    """The straight between a mixed roadway's pieces, m; drawn per gap (v0-v3: 5)."""
    design_width_after_junction: bool = True
    """In mixed roadways, after a junction into a branch of another width, the roadway goes back to
    its design width for the pieces that follow (a narrow branch would make their curves too
    tight for the loader); False in ``MineNav-v0``, where they keep the branch's width."""
    side_branch_straight: float = 0.5
    """The probability that the route passes a single side branch straight on (the side T's of
    the intersection and multi-intersection families), 0-1; otherwise it turns into it."""

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("width", 4.0, 7.0), ("roughness", 0.0, 0.3), ("lead", 0.0, 200.0), ("branch_width_ratio", 0.5, 2.0),
            ("turn_radius", 0.5, 5.0), ("curve_radius", 3.0, 200.0), ("curve_angle", 5.0, 170.0),
            ("turn_widening", 0.0, 10.0), ("corner_radius", 0.0, 20.0), ("slash", 0.0, 20.0),
            ("piece_gap", 0.0, 200.0), ("branch_length", 5.0, 100.0),
        ):  # fmt: skip
            object.__setattr__(self, name, span(self, name, lo, hi))
        in_range(self, "side_branch_straight", 0.0, 1.0)
        in_range(self, "bell", 0.0, 1.0)
        in_range(self, "widening_share", 0.0, 1.0)
        in_range(self, "square_jitter_deg", 0.0, 45.0)
        in_range(self, "fit_yaw_deg", 0.0, 30.0)
        positive(self, "correlation_length")
        positive(self, "exit_widening", "min_turn_radius", allow_zero=True)
        if self.fit_clearance is not None:
            positive(self, "fit_clearance", allow_zero=True)
        object.__setattr__(
            self, "mixed_pieces", enum_value(MixedPieces, self.mixed_pieces, "RoadwayConfig.mixed_pieces")
        )
        lo, hi = self.straight_length
        if not (20.0 <= lo <= hi):
            raise ValueError(f"RoadwayConfig.straight_length must satisfy 20 <= lo <= hi, got {self.straight_length}")

    @property
    def design_width(self) -> float:
        """The drift width a controller may take as the design's, m: ``width``, or the middle of its range."""
        return 0.5 * (self.width[0] + self.width[1]) if isinstance(self.width, tuple) else self.width


def span(config: object, name: str, lo: float, hi: float) -> Span:
    """``config.name`` as a ``Span`` (a number, or a (lo, hi) pair with lo <= hi) within [lo, hi];
    raises ``ValueError`` naming the field and the valid form."""
    value = getattr(config, name)
    where = f"{type(config).__name__}.{name}"
    if isinstance(value, (list, tuple)):
        if len(value) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            raise ValueError(f"{where} must be a number or a [lo, hi] pair of numbers, got {value!r}")
        a, b = float(value[0]), float(value[1])
        if not (lo <= a <= b <= hi):
            raise ValueError(f"{where} must be a range [lo, hi] with {lo:g} <= lo <= hi <= {hi:g}, got {list(value)}")
        return (a, b)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
        raise ValueError(f"{where} must be a number in [{lo:g}, {hi:g}] or a [lo, hi] range, got {value!r}")
    return float(value)


def draw(rng: np.random.Generator, value: Span) -> float:
    """A value of a ``Span``: itself, or a uniform draw from its range."""
    return float(rng.uniform(value[0], value[1])) if isinstance(value, tuple) else value


_LEAD = 8.0  # m of closed roadway behind the start and beyond the goal
_REACH = 15.0  # m: a junction's neighbourhood, where its corners are cut back and other route parts keep out


@dataclass
class _Builder:
    """Turtle that lays a route centreline and collects the roadway's area as polygons."""

    rng: np.random.Generator
    width: float
    """Width of the drift being laid, m."""
    cfg: RoadwayConfig = field(default_factory=RoadwayConfig)
    """What the junctions and curves draw their geometry from."""
    shapes: np.random.Generator | None = None
    """The generator of the shapes' draws (``shape``): the radii, widenings, bells, corners, branch
    widths and angles of square junctions, and the walls' roughness; None: ``rng``. ``generate`` redraws a roadway
    that does not fit the loader with the same layout and other shapes first."""
    pts: list[tuple[float, float]] = field(default_factory=list)
    heading: float = 0.0
    areas: list[Polygon] = field(default_factory=list)
    junctions: list[Junction] = field(default_factory=list)
    roughness: float | None = None
    """The layout's own wall roughness sigma, m (None: the config's)."""
    must_fit: bool = False
    """Redraw unless a loader centred on the route keeps clear of the rough walls all along it
    (narrow drifts, where the roughness alone can close the way)."""
    corners: list[tuple[np.ndarray, float]] = field(default_factory=list)
    """(centre, radius) of each junction whose rock corners are cut back (``RoadwayConfig.corner_radius``)."""
    _piece_start: int = 0

    def __post_init__(self) -> None:
        self.pts = [(-_LEAD, 0.0), (0.0, 0.0)]

    def draw(self, value: Span) -> float:
        """A value of a ``Span`` option, drawn from the layout's generator."""
        return draw(self.rng, value)

    def shape(self, value: Span) -> float:
        """A value of a ``Span`` option, drawn from the shapes' generator (``shapes``)."""
        return draw(self.shapes or self.rng, value)

    def square(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """A square junction's left and right branches, (angle rad, width m): at 90 deg within
        ``square_jitter_deg``, each ``branch_width_ratio`` times the drift's width."""
        out = []
        for side in (1.0, -1.0):
            jitter = self.cfg.square_jitter_deg
            angle = math.pi / 2 + (math.radians(self.shape((-jitter, jitter))) if jitter else 0.0)
            ratio = self.cfg.branch_width_ratio
            width = self.width if ratio == 1.0 else float(np.clip(self.width * self.shape(ratio), 4.0, 7.0))
            out.append((side * angle, width))
        return out[0], out[1]

    def lead(self) -> None:
        """The extra straight before the first piece (``RoadwayConfig.lead``)."""
        length = self.draw(self.cfg.lead)
        if length > 0.0:
            self.straight(length)

    @property
    def pos(self) -> np.ndarray:
        return np.array(self.pts[-1])

    def length(self) -> float:
        p = np.array(self.pts[1:])
        return float(np.hypot(*np.diff(p, axis=0).T).sum())

    def straight(self, length: float) -> None:
        if length <= 0.0:  # no repeated vertex: the route's segments all have a length
            return
        c, s = math.cos(self.heading), math.sin(self.heading)
        n = max(1, math.ceil(length / 2.0))
        x, y = self.pts[-1]
        self.pts.extend((x + c * length * k / n, y + s * length * k / n) for k in range(1, n + 1))

    def arc(self, radius: float, angle: float) -> None:
        """Turn by ``angle`` (rad, left positive) on a circle of ``radius`` (m)."""
        sign = 1.0 if angle > 0 else -1.0
        cx = self.pos[0] - sign * radius * math.sin(self.heading)
        cy = self.pos[1] + sign * radius * math.cos(self.heading)
        a0 = self.heading - sign * math.pi / 2.0
        n = max(2, math.ceil(abs(angle) * radius / 0.5))
        for k in range(1, n + 1):
            a = a0 + angle * k / n
            self.pts.append((cx + radius * math.cos(a), cy + radius * math.sin(a)))
        self.heading += angle

    def _close_piece(self) -> None:
        piece = self.pts[self._piece_start :]
        if len(piece) >= 2:
            self.areas.append(
                LineString(np.asarray(piece)).buffer(self.width / 2.0, cap_style="flat", join_style="round")
            )
        self._piece_start = max(0, len(self.pts) - 2)  # overlap one segment: no sliver between pieces

    def design_width(self, width: float) -> None:
        """From here on the roadway is ``width`` wide (m), with a step in the walls where it changes."""
        if width != self.width:
            self._close_piece()
            self.width = width

    def junction(
        self,
        branches: list[tuple[float, float]],
        take: int | None,
        through: bool = True,
        approach: float = 12.0,
        bell: bool = True,
        slash: float | None = None,
    ) -> None:
        """A junction ``approach`` m ahead. ``branches``: (angle rad, left positive; width m).

        ``take`` is the index of the branch the route follows, or ``None`` to go straight on
        (which needs ``through``: the drift continues beyond the junction). ``bell``: a mined-out
        bell rounds the inside corners of a turn. ``slash``: each corner where a branch wall
        meets the drift's is cut off by a triangle with legs this long along both walls, m (None:
        ``RoadwayConfig.slash``). ``RoadwayConfig`` sets the rest: the route's radius through the
        turn, whether a bell is mined (``bell``), the widening along the turn, the corners' radius.
        """
        cfg = self.cfg
        w = self.width
        taken = branches[take] if take is not None else None
        radius = max(self.shape(cfg.turn_radius) * w, cfg.min_turn_radius) if taken else w
        tangent = radius * math.tan(abs(taken[0]) / 2.0) if taken else 0.0
        self.straight(max(approach, tangent) - tangent)
        d = np.array([math.cos(self.heading), math.sin(self.heading)])
        centre = self.pos + d * tangent
        route_s = self.length() + tangent
        if taken is not None and bell and (cfg.bell >= 1.0 or self.shape((0.0, 1.0)) < cfg.bell):
            self.areas.append(Point(centre).buffer(0.9 * max(w, taken[1])))  # a bell rounds the turn's inside corners
        slash = self.shape(cfg.slash) if slash is None else slash
        if slash > 0:
            self.areas.extend(_slashes(centre, self.heading, w, branches, slash))
        for i, (angle, bw) in enumerate(branches):
            if i == take:
                continue
            a = self.heading + angle
            tip = centre + self.shape(cfg.branch_length) * np.array([math.cos(a), math.sin(a)])
            self.areas.append(LineString(np.stack([centre, tip])).buffer(bw / 2.0, cap_style="flat"))
        command = Command.STRAIGHT if taken is None else Command.LEFT if taken[0] > 0 else Command.RIGHT
        geometry = tuple(Branch(angle, bw, i == take) for i, (angle, bw) in enumerate(branches))
        centre_xy = (float(centre[0]), float(centre[1]))
        self.junctions.append(Junction(route_s, command, centre_xy, self.heading, w, geometry))
        if taken is None:
            if not through:
                raise ValueError("a junction with no through drift needs a branch to take")
            self.straight(2.0 * w)
        else:
            self._close_piece()
            arc_from = len(self.pts) - 1
            self.arc(radius, taken[0])
            # intersections are mined out along the turn (and beyond it) so that a 10 m loader can make it
            swept = np.asarray(self.pts[arc_from:])
            if cfg.exit_widening > 0:
                ahead = np.array([math.cos(self.heading), math.sin(self.heading)])
                swept = np.vstack([swept, swept[-1] + cfg.exit_widening * ahead])
            widened = cfg.widening_share >= 1.0 or self.shape((0.0, 1.0)) < cfg.widening_share
            self.areas.append(LineString(swept).buffer(0.5 * w + (self.shape(cfg.turn_widening) if widened else 0.0)))
            if through:  # the drift goes on beyond the junction, from where the route leaves it
                tip = centre + self.shape(cfg.branch_length) * d
                self.areas.append(LineString(np.stack([centre - tangent * d, tip])).buffer(w / 2.0, cap_style="flat"))
            self._close_piece()
            self.width = taken[1]
            self.straight(w)
        corner = self.shape(cfg.corner_radius)
        if corner > 0.0:
            self.corners.append((centre, corner))

    def chamber(self, across: float, length: float, drawpoints: int) -> None:
        """A stope: a chamber ``across`` m wide and ``length`` m long along the route, with drawpoints."""
        d = np.array([math.cos(self.heading), math.sin(self.heading)])
        nrm = np.array([-d[1], d[0]])
        self.straight(6.0)
        start = self.pos.copy()
        self.straight(length)
        box = Polygon(
            [
                start + nrm * across / 2.0,
                start + d * length + nrm * across / 2.0,
                start + d * length - nrm * across / 2.0,
                start - nrm * across / 2.0,
            ]
        )
        self.areas.append(box)
        for k in range(drawpoints):
            side = 1.0 if k % 2 == 0 else -1.0
            t = (k // 2 + 1) / (drawpoints // 2 + 2) * length
            base = start + d * t + side * nrm * (across / 2.0 - 0.5)
            tip = base + side * nrm * float(self.rng.uniform(6.0, 10.0))
            self.areas.append(LineString(np.stack([base, tip])).buffer(2.2, cap_style="flat"))
        self.straight(6.0)

    def finish(self, name: str, roughness: Roughness | None, tail: float = 15.0) -> Scenario:
        self.straight(tail + _LEAD)
        self._close_piece()
        area = unary_union(self.areas)
        for centre, radius in self.corners:  # a closing within the junction's reach fills its rock corners
            reach = Point(centre).buffer(3.0 * _REACH)
            closed = area.intersection(reach).buffer(radius).buffer(-radius)
            area = area.union(closed.intersection(Point(centre).buffer(2.0 * _REACH)))
        if area.geom_type != "Polygon":
            raise _Retry
        rings = [area.exterior, *list(area.interiors)]
        walls = tuple(shapely.get_coordinates(shapely.simplify(r, 0.01)) for r in rings)
        full = np.array(self.pts)
        s = cumulative_length(full)
        keep = (s >= _LEAD - 1e-9) & (s <= s[-1] - _LEAD + 1e-9)
        route = full[keep]
        # self-overlap: distant parts of the route must not come close to each other
        rs = resample(route, 4.0)
        apart, near = 6.0 * self.width + 30.0, 2.0 * self.width + _REACH
        if _comes_near_itself(rs, cumulative_length(rs), apart, near):
            raise _Retry
        h = math.atan2(route[1, 1] - route[0, 1], route[1, 0] - route[0, 0])
        nominal = polylines_to_segments(list(walls))
        junctions = tuple(_measure_mouths(j, nominal) for j in self.junctions)
        return Scenario(
            walls, route, (float(route[0, 0]), float(route[0, 1]), h), junctions, roughness, name, self.width
        )


def _slashes(
    centre: np.ndarray, heading: float, w: float, branches: list[tuple[float, float]], slash: float
) -> list[Polygon]:
    """The triangles that slash each corner between a branch's walls and the drift's (legs
    ``slash`` m along both walls, away from the mouth)."""
    d = np.array([math.cos(heading), math.sin(heading)])
    nrm = np.array([-d[1], d[0]])
    out = []
    for angle, bw in branches:
        side = 1.0 if angle > 0 else -1.0
        u = np.array([math.cos(heading + angle), math.sin(heading + angle)])  # along the branch
        across = np.array([-u[1], u[0]])
        for k in (-1.0, 1.0):  # the branch's two walls
            # the corner: where the branch wall (offset k * bw/2 from its axis) meets the drift wall
            off = centre + k * 0.5 * bw * across
            wall = centre + side * 0.5 * w * nrm
            t = ((wall - off) @ nrm) / (u @ nrm)
            corner = off + t * u
            away = d if k * (across @ d) > 0 else -d  # along the drift wall, away from the mouth
            out.append(Polygon([corner, corner + slash * away, corner + slash * u]))
    return out


_FIT_CLEARANCE = 0.45  # m: what a loader centred on the route keeps from the rough walls (``must_fit``)


def _loader_fits(
    scenario: Scenario,
    vehicle: VehicleConfig,
    step: float = 0.5,
    clearance: float = _FIT_CLEARANCE,
    yaw: float = 0.0,
) -> bool:
    """Do both bodies, the joint on the route every ``step`` m and each body along the route's
    direction at its own centre, keep ``clearance`` from the rough walls? (The narrow drifts' margin,
    ``_FIT_CLEARANCE``, covers the start noise and the first steering correction.) With ``yaw``
    (rad), from a loader's length before each junction turn to two after its centre, so must the
    loader turned by it about the joint either way, by a quarter of the clearance: a loader leaves a
    junction turn with some heading error, into a branch that may be narrow."""
    # only walls nearer than the clearance matter, so that is the contact model's reach
    model = ContactModel(scenario.wall_segments(), vehicle.boxes, clearance)
    route = resample(scenario.route, step)
    s = cumulative_length(route)
    heading = np.unwrap(np.arctan2(*np.diff(route, axis=0).T[::-1]))
    heading = np.append(heading, heading[-1])
    # the closed lead-in and lead-out hold the bodies at either end
    th_f = np.interp(s + 0.5 * vehicle.front_overhang, s, heading)
    th_r = np.interp(s - 0.5 * vehicle.rear_overhang, s, heading)
    x, y = route[:, 0], route[:, 1]
    if model.any_within(x, y, th_f, th_r, clearance):
        return False
    if yaw:
        near = np.zeros(len(route), dtype=bool)
        for j in scenario.junctions:
            if j.command is not Command.STRAIGHT:
                near |= (-vehicle.length <= s - j.s) & (s - j.s <= 2.0 * vehicle.length)
        x, y, th_f, th_r = x[near], y[near], th_f[near], th_r[near]
        if any(model.any_within(x, y, th_f + d, th_r + d, 0.25 * clearance) for d in (-yaw, yaw)):
            return False
    return True


_MOUTH_PROBE = 0.25  # m beyond the drift's wall line: a wall crossing that probe line bounds the mouth


def _measure_mouths(junction: Junction, segments: np.ndarray) -> Junction:
    """The junction with each branch's mouth measured on the roadway's walls (``Branch.mouth``):
    the probe line just beyond the drift's wall line, on the branch's side, is free from where
    the branch axis crosses it to the nearest wall crossing on either hand."""
    assert junction.centre is not None and junction.heading is not None and junction.width is not None
    c, s = math.cos(junction.heading), math.sin(junction.heading)
    # the walls in the junction's frame: along the drift (t) and across it (left +)
    dx, dy = segments[:, [0, 2]] - junction.centre[0], segments[:, [1, 3]] - junction.centre[1]
    t, n = c * dx + s * dy, -s * dx + c * dy
    branches = []
    for b in junction.branches:
        probe = b.side * (0.5 * junction.width + _MOUTH_PROBE)
        crossing = b.crossing(junction.width)
        n0, n1 = n[:, 0] - probe, n[:, 1] - probe
        hits = (n0 * n1 <= 0.0) & (n0 != n1)
        with np.errstate(divide="ignore", invalid="ignore"):
            th = t[hits, 0] + (t[hits, 1] - t[hits, 0]) * n0[hits] / (n0[hits] - n1[hits])
        before, after = th[th <= crossing], th[th > crossing]
        if not len(before) or not len(after):
            branches.append(b)
            continue
        branches.append(dataclasses.replace(b, mouth=(float(before.max()), float(after.min()))))
    return dataclasses.replace(junction, branches=tuple(branches))


@numba.njit(cache=True)
def _comes_near_itself(pts: np.ndarray, s: np.ndarray, apart: float, near: float) -> bool:
    """Do two points more than ``apart`` m apart along the polyline lie within ``near`` m of each other?"""
    near2 = near * near
    for i in range(pts.shape[0]):
        for j in range(i + 1, pts.shape[0]):
            if s[j] - s[i] > apart and (pts[i, 0] - pts[j, 0]) ** 2 + (pts[i, 1] - pts[j, 1]) ** 2 < near2:
                return True
    return False


class _Retry(Exception):
    """The random layout overlapped itself; draw again."""


def _turn_angle(rng: np.random.Generator, angle: Span) -> float:
    """A turn of ``angle`` deg (drawn from its range) to either side, rad, left positive."""
    return math.radians(draw(rng, angle)) * rng.choice([-1.0, 1.0])


def _intersection(b: _Builder, rng: np.random.Generator, kind: str | None = None, straight: float = 0.5) -> None:
    kind = kind or str(rng.choice(["side_t", "end_t", "cross"]))
    left, right = b.square()
    if kind == "cross":
        b.junction([left, right], take=[0, 1, None][rng.integers(3)])
    elif kind == "end_t":
        b.junction([left, right], take=int(rng.integers(2)), through=False)
    else:
        branch = left if rng.random() < 0.5 else right
        b.junction([branch], take=None if rng.random() < straight else 0)


def _irregular(b: _Builder, rng: np.random.Generator) -> None:
    n = int(rng.integers(1, 3))
    sides = [1.0, -1.0] if n == 2 else [float(rng.choice([-1.0, 1.0]))]
    branches = []
    for side in sides:
        angle = math.radians(rng.uniform(30.0, 150.0)) * side
        bw = float(np.clip(b.width * rng.uniform(0.7, 1.3), 4.0, 7.0))
        branches.append((angle, bw))
    takeable = [i for i, (a, _) in enumerate(branches) if abs(a) <= math.radians(95.0)]
    take = int(rng.choice(takeable)) if takeable and rng.random() < 0.6 else None
    b.junction(branches, take=take)


def _chamber(b: _Builder, rng: np.random.Generator) -> None:
    b.chamber(float(rng.uniform(10.0, 25.0)), float(rng.uniform(20.0, 40.0)), int(rng.integers(2, 5)))


def _lay_straight(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.lead()
    b.straight(float(rng.uniform(*cfg.straight_length)))


def _lay_turn(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig | None = None, lead: float = 20.0) -> None:
    b.straight(lead)
    b.arc(b.shape(b.cfg.curve_radius), _turn_angle(rng, b.cfg.curve_angle))


def _lay_intersection(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.lead()
    b.straight(8.0)
    _intersection(b, rng, straight=cfg.side_branch_straight)


def _lay_multi_intersection(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.lead()
    b.straight(8.0)
    for k in range(int(rng.integers(3, 5))):
        _intersection(b, rng, kind="cross" if k % 2 else "side_t", straight=cfg.side_branch_straight)
        b.straight(float(rng.uniform(8.0, 20.0)))


def _lay_irregular(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.lead()
    b.straight(8.0)
    _irregular(b, rng)


def _lay_stope(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.lead()
    b.straight(10.0)
    _chamber(b, rng)


def _y(b: _Builder, rng: np.random.Generator) -> None:
    """One branch at 30-150 deg to either side, no bell; the route takes it (up to 95 deg) 60 % of the time."""
    angle = math.radians(rng.uniform(30.0, 150.0)) * float(rng.choice([-1.0, 1.0]))
    bw = float(np.clip(b.width * rng.uniform(0.8, 1.2), 4.0, 7.0))
    take = 0 if abs(angle) <= math.radians(95.0) and rng.random() < 0.6 else None
    b.junction([(angle, bw)], take=take, bell=False)


def _lay_y_junction(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.lead()
    b.straight(8.0)
    _y(b, rng)


def _slashed(b: _Builder, rng: np.random.Generator) -> None:
    """A square crossing or side junction whose corners are slashed by 0-8 m."""
    slash = float(rng.uniform(0.0, 8.0))
    left, right = b.square()
    if rng.random() < 0.5:  # a crossing
        b.junction([left, right], take=[0, 1, None][rng.integers(3)], bell=False, slash=slash)
    else:
        branch = left if rng.random() < 0.5 else right
        b.junction([branch], take=None if rng.random() < 0.5 else 0, bell=False, slash=slash)


def _lay_slashed_crosscut(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.lead()
    b.straight(8.0)
    _slashed(b, rng)


def _lay_narrow_rough(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.width = float(rng.uniform(4.0, 4.5))  # from the start: nothing is laid yet
    b.roughness = float(rng.uniform(0.1, 0.2))
    b.must_fit = True
    b.lead()
    b.straight(float(rng.uniform(15.0, 30.0)))
    b.arc(float(rng.uniform(20.0, 30.0)), _turn_angle(rng, (10.0, 30.0)))
    b.straight(float(rng.uniform(10.0, 25.0)))


def _s_bend(b: _Builder, rng: np.random.Generator) -> None:
    """Reverse curves of 30-90 deg each, 0-10 m apart."""
    first = _turn_angle(rng, (30.0, 90.0))
    b.arc(b.shape(b.cfg.curve_radius), first)
    b.straight(float(rng.uniform(0.0, 10.0)))
    b.arc(b.shape(b.cfg.curve_radius), -math.copysign(math.radians(rng.uniform(30.0, 90.0)), first))


def _lay_s_bend(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.lead()
    b.straight(15.0)
    _s_bend(b, rng)


def _close_junctions(b: _Builder, rng: np.random.Generator, first_approach: float = 12.0) -> None:
    """Two to four square junctions 15-30 m apart, centre to centre (two turns in a row 25-30 m)."""
    first = len(b.junctions)
    for _ in range(int(rng.integers(2, 5))):
        w = b.width
        left, right = b.square()
        branches = [left, right] if rng.random() < 0.5 else [left if rng.random() < 0.5 else right]
        take = int(rng.integers(len(branches))) if rng.random() < 0.4 else None
        # centre to centre: the 2 w the last junction leaves behind (straight on, or through its
        # turn) plus this one's approach, which must hold a 90 deg turn's tangent (w)
        # (two turns in a row, 25-30 m: closer, the oracle's pure pursuit cuts the second's corner)
        turns_twice = take is not None and b.junctions and b.junctions[-1].command != Command.STRAIGHT
        spacing = float(rng.uniform(25.0 if turns_twice else 15.0, 30.0))
        b.junction(
            branches, take=take, approach=max(spacing - 2.0 * w, w) if len(b.junctions) > first else first_approach
        )


def _lay_close_junctions(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.lead()
    b.straight(8.0)
    _close_junctions(b, rng)


# the pieces of a mixed roadway, each with its probability
_PAPER_PIECES: dict[str, tuple[float, Callable[[_Builder, np.random.Generator], None]]] = {
    "straight": (0.2, lambda b, rng: b.straight(float(rng.uniform(15.0, 35.0)))),
    "turn": (0.25, lambda b, rng: _lay_turn(b, rng, lead=5.0)),
    "intersection": (0.3, _intersection),
    "irregular": (0.15, _irregular),
    "stope": (0.1, _chamber),
}
_ALL_PIECES: dict[str, tuple[float, Callable[[_Builder, np.random.Generator], None]]] = {
    "straight": (0.12, _PAPER_PIECES["straight"][1]),
    "turn": (0.16, _PAPER_PIECES["turn"][1]),
    "intersection": (0.2, _intersection),
    "irregular": (0.12, _irregular),
    "stope": (0.08, _chamber),
    "y_junction": (0.12, _y),
    "slashed_crosscut": (0.08, _slashed),
    "s_bend": (0.06, _s_bend),
    "close_junctions": (0.06, _close_junctions),
}
MIXED_PIECES = {MixedPieces.PAPER: _PAPER_PIECES, MixedPieces.ALL: _ALL_PIECES}
"""The pieces a mixed roadway draws from, each with its probability (``RoadwayConfig.mixed_pieces``)."""


def _lay_mixed(b: _Builder, rng: np.random.Generator, cfg: RoadwayConfig) -> None:
    b.lead()
    b.straight(10.0)
    pieces = MIXED_PIECES[cfg.mixed_pieces]
    names = list(pieces)
    weights = [p for p, _ in pieces.values()]
    design = b.width
    for _piece in range(int(rng.integers(3, 6))):
        pieces[str(rng.choice(names, p=weights))][1](b, rng)
        b.straight(b.draw(cfg.piece_gap))
        if cfg.design_width_after_junction:
            b.design_width(design)


LayoutFn = Callable[[_Builder, np.random.Generator, RoadwayConfig], None]
"""Lays one family's roadway with the builder, drawing from the generator."""

LAYOUTS: dict[Family, LayoutFn] = {
    Family.STRAIGHT: _lay_straight,
    Family.TURN: _lay_turn,
    Family.INTERSECTION: _lay_intersection,
    Family.MULTI_INTERSECTION: _lay_multi_intersection,
    Family.IRREGULAR_INTERSECTION: _lay_irregular,
    Family.STOPE: _lay_stope,
    Family.MIXED: _lay_mixed,
    Family.Y_JUNCTION: _lay_y_junction,
    Family.SLASHED_CROSSCUT: _lay_slashed_crosscut,
    Family.NARROW_ROUGH: _lay_narrow_rough,
    Family.S_BEND: _lay_s_bend,
    Family.CLOSE_JUNCTIONS: _lay_close_junctions,
}
"""Each family's layout function: a new family is an entry here (and a ``Family`` member)."""


SHAPE_TRIES = 10
"""How many shapes ``generate`` tries for one layout before it draws another layout (since v4)."""


def generate(family: str | Family, rng: np.random.Generator, config: RoadwayConfig | Mapping | None = None) -> Scenario:
    """Generate a scenario of a built-in family, reproducibly from ``rng``."""
    fam = enum_value(Family, family, "scenario family")
    cfg = build(RoadwayConfig, config, "RoadwayConfig")
    # Since v4 a roadway that does not fit is redrawn with the same layout (the same draws from
    # rng) and other shapes, up to SHAPE_TRIES times, before the layout is redrawn: rejecting whole
    # roadways would favour the layouts that fit most easily, straight-on passes over turns.
    shapes = np.random.default_rng(rng.bit_generator.random_raw()) if cfg.fit_clearance is not None else None
    layout = rng.bit_generator.state
    for attempt in range(50 * SHAPE_TRIES if shapes is not None else 50):
        if shapes is not None:
            if attempt % SHAPE_TRIES:
                rng.bit_generator.state = layout
            else:
                layout = rng.bit_generator.state
        width = float(rng.uniform(4.0, 7.0)) if cfg.random_width else draw(rng, cfg.width)
        b = _Builder(rng, width, cfg, shapes)
        try:
            LAYOUTS[fam](b, rng, cfg)
            sigma = b.shape(cfg.roughness) if b.roughness is None else b.roughness
            seed = int((shapes or rng).integers(2**31))
            rough = Roughness(sigma, cfg.correlation_length, seed) if sigma > 0 else None
            scenario = b.finish(f"{fam.value}", rough)
            clearance = _FIT_CLEARANCE if b.must_fit else cfg.fit_clearance
            yaw = 0.0 if b.must_fit else math.radians(cfg.fit_yaw_deg)
            if clearance is not None and not _loader_fits(scenario, VehicleConfig(), clearance=clearance, yaw=yaw):
                continue
            return scenario
        except _Retry:
            continue
    raise RuntimeError(f"could not lay out a {fam.value} scenario in 50 draws")


FAMILIES: tuple[str, ...] = tuple(f.value for f in Family)
