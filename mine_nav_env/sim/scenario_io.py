"""Scenario files: YAML and JSON in the scenario schema, and DXF mine plans, loaded and validated.

``load_scenario`` checks the whole loader, not only a point: both bodies' rectangles must keep
clear of every wall at the start and at the goal; every error is a ``ScenarioError`` naming the
file and the field.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import yaml

from mine_nav_common.options import build

from .contact import ContactModel, segment_box_distance
from .dxf import PlanConfig, PlanError, read_plan
from .geometry import point_segment_distance, polylines_to_segments, segments_intersect
from .scenario import Command, Junction, Roughness, Scenario, ScenarioError
from .vehicle import VehicleConfig

SCENARIO_SUFFIXES = (".yaml", ".yml", ".json", ".dxf")
"""The scenario files ``load_scenario`` reads: YAML, JSON and DXF mine plans."""
_TOP_KEYS = ("name", "walls", "route", "plan", "start", "roughness", "junctions", "width")
_START_CLEARANCE = 1.0  # m: the start point must be at least this far from every wall
_START_ON_ROUTE = 1.0  # m: and at most this far from the route
_FOOTPRINT_CLEARANCE = 0.1  # m: the loader's rectangles at the start and at the goal keep this clear of walls


def _footprint_problem(
    segs: np.ndarray, pose: tuple[float, float, float], vehicle: VehicleConfig, route_segs: np.ndarray
) -> tuple[str, tuple[float, float, float, float]] | None:
    """None when both bodies' rectangles, the joint at ``pose`` and both bodies along its heading,
    keep ``_FOOTPRINT_CLEARANCE`` from every wall; else (which wall they meet and how far to move
    along the heading, keeping the joint within ``_START_ON_ROUTE`` of the route, or that no such
    move clears it; that wall)."""
    boxes = vehicle.boxes
    x, y, th = pose
    reach = 30.0 + 2.0 * vehicle.length  # the farthest move tried, and the loader's extent
    lo_x, hi_x = np.minimum(segs[:, 0], segs[:, 2]), np.maximum(segs[:, 0], segs[:, 2])
    lo_y, hi_y = np.minimum(segs[:, 1], segs[:, 3]), np.maximum(segs[:, 1], segs[:, 3])
    near = (lo_x <= x + reach) & (hi_x >= x - reach) & (lo_y <= y + reach) & (hi_y >= y - reach)
    segs = segs[near]  # the contact grid spans only the walls near the pose, however large the plan
    if len(segs) == 0:
        return None
    model = ContactModel(segs, boxes, 2.0 * vehicle.length)
    c, s = math.cos(th), math.sin(th)

    def clear(shift: float) -> bool:
        return model.distance(x + shift * c, y + shift * s, th, th) >= _FOOTPRINT_CLEARANCE - 1e-9

    def on_route(shift: float) -> bool:
        point = np.array([[x + shift * c, y + shift * s]])
        return bool(point_segment_distance(point, route_segs)[0] <= _START_ON_ROUTE)

    if clear(0.0):
        return None
    # the wall nearest the rectangles, in the bodies' frame
    dx, dy = segs[:, [0, 2]] - x, segs[:, [1, 3]] - y
    along, across = c * dx + s * dy, -s * dx + c * dy
    local = np.column_stack([along[:, 0], across[:, 0], along[:, 1], across[:, 1]])
    gaps = [min(segment_box_distance(*seg, *box) for box in boxes) for seg in local]
    j = int(np.argmin(gaps))
    seg = (float(segs[j, 0]), float(segs[j, 1]), float(segs[j, 2]), float(segs[j, 3]))
    wall = f"the wall from ({seg[0]:g}, {seg[1]:g}) to ({seg[2]:g}, {seg[3]:g})"
    body = f"the loader ({vehicle.front_overhang:g} m ahead of the joint, {vehicle.rear_overhang:g} m behind it, {vehicle.width:g} m wide)"
    for k in range(1, 121):
        for sign, way in ((1.0, "forward"), (-1.0, "back")):
            if on_route(sign * 0.25 * k) and clear(sign * 0.25 * k):
                move = f"move it {0.25 * k:g} m {way} along its heading"
                return f"puts {body} within {_FOOTPRINT_CLEARANCE} m of {wall}: {move}", seg
    return (
        f"puts {body} within {_FOOTPRINT_CLEARANCE} m of {wall}, and the loader cannot fit there: no move "
        "along its heading that keeps it on the route clears it (turn it along the route)",
        seg,
    )


def _read_plan(data: Mapping, source: str, fail: Callable[..., ScenarioError]) -> dict[str, Any]:
    """The walls and route of the DXF plan that a scenario's ``plan`` names (its ``file``
    relative to the scenario file), with the rest of ``plan`` as ``PlanConfig`` fields."""
    plan = data["plan"]
    if not isinstance(plan, Mapping) or "file" not in plan:
        raise fail("plan", "must be a mapping {file, walls_layer, route_layer, units, tolerance} with a 'file'")
    clash = sorted({"walls", "route"} & set(data))
    if clash:
        raise fail("plan", f"gives the walls and the route: remove {clash}")
    try:
        config = build(PlanConfig, {k: v for k, v in plan.items() if k != "file"}, "plan")
    except (TypeError, ValueError) as exc:
        raise fail("plan", str(exc)) from None
    path = Path(str(plan["file"]))
    if not path.is_absolute() and not source.startswith("<"):
        path = Path(source).parent / path
    try:
        return read_plan(path, config)
    except PlanError as exc:
        raise fail("plan", f"names a plan that cannot be read: {exc}") from None


def _points(value: Any, where: str, fail: Callable[[str, str], ScenarioError]) -> np.ndarray:
    if not isinstance(value, (list, tuple)) or len(value) < 2:
        raise fail(where, "must be a list of at least two [x, y] points")
    pts = []
    for i, p in enumerate(value):
        if not isinstance(p, (list, tuple)) or len(p) != 2:
            raise fail(f"{where}[{i}]", f"must be a pair [x, y], got {p!r}")
        for v in p:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise fail(f"{where}[{i}]", f"coordinates must be numbers, got {v!r}")
            if not math.isfinite(v):
                raise fail(f"{where}[{i}]", f"coordinates must be finite, got {v!r}")
        pts.append((float(p[0]), float(p[1])))
    return np.array(pts)


def scenario_from_dict(
    data: Any,
    source: str = "<scenario>",
    vehicle: VehicleConfig | None = None,
    footprint: bool = True,
    lenient: bool = False,
) -> Scenario:
    """Validate plain data in the file schema and build a ``Scenario``; raise ``ScenarioError``.

    The route may not cross a wall; the start must lie on the route (within 1 m), at least 1 m
    from every wall, and head along the route (within 90 deg); and the ``vehicle``'s two
    rectangles (default: ``VehicleConfig()``) must keep clear of the walls with the joint at the
    start and at the route's end (the goal), both bodies along the route (``footprint=False``
    skips that check). A route vertex written twice in a row (as CAD exports write polylines) is
    dropped: the route is the same. ``lenient=True`` checks only that the data can be read, to
    look at a file that fails the rest.
    """

    def fail(where: str, what: str, **geometry: Any) -> ScenarioError:
        return ScenarioError(f"{source}: field '{where}' {what}", where, **geometry)

    if not isinstance(data, Mapping):
        raise ScenarioError(f"{source}: the file must hold a mapping with keys {list(_TOP_KEYS)}")
    unknown = sorted(set(data) - set(_TOP_KEYS), key=repr)
    if unknown:
        raise ScenarioError(f"{source}: unknown key(s) {unknown}; valid keys: {list(_TOP_KEYS)}")
    if "plan" in data:
        data = {**data, **_read_plan(data, source, fail)}
    for key in ("walls", "route"):
        if key not in data:
            raise fail(key, "is missing (required, or a 'plan')")
    if not isinstance(data["walls"], list) or not data["walls"]:
        raise fail("walls", "must be a non-empty list of polylines")
    walls = tuple(_points(w, f"walls[{i}]", fail) for i, w in enumerate(data["walls"]))
    route = _points(data["route"], "route", fail)
    keep = np.concatenate([[True], np.hypot(*np.diff(route, axis=0).T) > 1e-9])  # repeated vertices dropped
    route = route[keep]
    if len(route) < 2:
        raise fail("route", "has zero length")
    segs = polylines_to_segments(list(walls))
    if len(segs) == 0:
        raise fail("walls", "have no length: every polyline's points coincide")
    route_segs = polylines_to_segments([route])
    crossing = segments_intersect(route_segs, segs) if not lenient else np.zeros((0, 0), dtype=bool)
    if crossing.any():
        i, j = np.argwhere(crossing)[0]
        wall = tuple(float(v) for v in segs[j])
        raise fail(
            "route", f"crosses a wall: route segment {i} crosses wall segment {j} (counted from 0), {wall}", wall=wall
        )

    start_raw = data.get("start")
    if start_raw is None:
        d = route[1] - route[0]
        start = (float(route[0, 0]), float(route[0, 1]), math.atan2(d[1], d[0]))
    else:
        if not isinstance(start_raw, Mapping):
            raise fail("start", "must be a mapping {x, y, heading_deg}")
        bad = sorted(set(start_raw) - {"x", "y", "heading_deg"})
        if bad:
            raise fail("start", f"has unknown key(s) {bad}; valid keys: ['x', 'y', 'heading_deg']")
        vals = []
        for k in ("x", "y", "heading_deg"):
            v = start_raw.get(k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise fail(f"start.{k}", f"must be a finite number, got {v!r}")
            vals.append(float(v))
        start = (vals[0], vals[1], math.radians(vals[2]))
    p = np.array([start[:2]])
    wall_gap = point_segment_distance(p, segs)[0] if len(segs) else math.inf
    if not lenient and wall_gap < _START_CLEARANCE:
        raise fail("start", f"lies {wall_gap:.3f} m from a wall (at least {_START_CLEARANCE} m)")
    off = point_segment_distance(p, route_segs)[0]
    if not lenient and off > _START_ON_ROUTE:
        raise fail("start", f"is off the route: {off:.2f} m from it (at most {_START_ON_ROUTE} m)")
    nearest = int(np.argmin([point_segment_distance(p, route_segs[k : k + 1])[0] for k in range(len(route_segs))]))
    dx, dy = route_segs[nearest, 2] - route_segs[nearest, 0], route_segs[nearest, 3] - route_segs[nearest, 1]
    along = math.degrees(math.atan2(dy, dx))
    turned = (math.degrees(start[2]) - along + 180.0) % 360.0 - 180.0
    if not lenient and abs(turned) > 90.0:
        raise fail(
            "start.heading_deg",
            f"is {math.degrees(start[2]):g} deg, {abs(turned):.0f} deg off the route's heading there ({along:.1f} deg): "
            "the loader would start facing back along the route",
        )
    vehicle = vehicle or VehicleConfig()
    end_heading = math.atan2(route[-1, 1] - route[-2, 1], route[-1, 0] - route[-2, 0])
    goal = (float(route[-1, 0]), float(route[-1, 1]), end_heading)
    if footprint and not lenient and (problem := _footprint_problem(segs, start, vehicle, route_segs)):
        raise fail("start", problem[0], wall=problem[1], pose=start)
    if footprint and not lenient and (problem := _footprint_problem(segs, goal, vehicle, route_segs)):
        raise fail("route", f"ends where the loader cannot stop: the goal {problem[0]}", wall=problem[1], pose=goal)

    roughness = None
    if data.get("roughness") is not None:
        try:
            roughness = build(Roughness, data["roughness"], "roughness")
        except (TypeError, ValueError) as exc:
            raise fail("roughness", str(exc)) from None
    junctions = []
    raw_junctions = data.get("junctions") or []
    if not isinstance(raw_junctions, list):
        raise fail("junctions", f"must be a list of {{s, command}} mappings, got {raw_junctions!r}")
    for i, j in enumerate(raw_junctions):
        if not isinstance(j, Mapping) or set(j) != {"s", "command"}:
            raise fail(f"junctions[{i}]", "must be a mapping {s, command}")
        if isinstance(j["s"], bool) or not isinstance(j["s"], (int, float)) or not math.isfinite(j["s"]):
            raise fail(f"junctions[{i}].s", f"must be a finite number, got {j['s']!r}")
        names = [c.name.lower() for c in Command]
        if str(j["command"]).lower() not in names:
            raise fail(f"junctions[{i}].command", f"must be one of {names}, got {j['command']!r}")
        junctions.append(Junction(float(j["s"]), Command[str(j["command"]).upper()]))
    width = data.get("width")
    if width is not None and (isinstance(width, bool) or not isinstance(width, (int, float)) or not width > 0):
        raise fail("width", f"must be a positive number, got {width!r}")
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise fail("name", f"must be a string, got {name!r}")
    return Scenario(walls, route, start, tuple(sorted(junctions, key=lambda j: j.s)), roughness, name, width)


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, with YAML 1.2's floats: ``1e3`` and ``-2.5e-1`` are numbers (YAML 1.1
    wants a dot, so PyYAML reads them as strings)."""

    # a copy: add_implicit_resolver would otherwise change SafeLoader's own table
    yaml_implicit_resolvers: ClassVar[dict] = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def load_scenario(
    path: str | Path, vehicle: VehicleConfig | None = None, footprint: bool = True, lenient: bool = False, **plan: Any
) -> Scenario:
    """Load and validate a scenario file for ``vehicle`` (default ``VehicleConfig()``; see
    ``scenario_from_dict``); raise ``ScenarioError``.

    A YAML (safe-loaded, YAML 1.2 numbers) or JSON file in the scenario schema, whose ``plan``
    may take the walls and route from a DXF file; or a DXF mine plan itself, read with ``plan``'s
    keywords (``PlanConfig``: ``walls_layer``, ``route_layer``, ``units``, ``tolerance``), e.g.
    ``load_scenario("level-3.dxf", walls_layer="DRIVES", route_layer="CENTRELINE")``.
    """
    path = Path(path)
    if path.is_dir():
        raise ScenarioError(f"{path}: is a directory, not a scenario file")
    if not path.exists():
        raise ScenarioError(f"{path}: no such scenario file")
    if path.suffix.lower() == ".dxf":
        try:
            config = build(PlanConfig, plan, "plan")
        except (TypeError, ValueError) as exc:
            raise ScenarioError(f"{path}: {exc}") from None
        try:
            data = read_plan(path, config)
        except PlanError as exc:
            raise ScenarioError(str(exc)) from None
        return scenario_from_dict(data, str(path), vehicle, footprint, lenient)
    if plan:
        raise ScenarioError(f"{path}: {sorted(plan)} apply to DXF plans; in a YAML or JSON file, give them in 'plan'")
    raw = path.read_bytes()
    if b"\x00" in raw:
        raise ScenarioError(f"{path}: a binary file, not a YAML or JSON scenario")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text (byte {raw[exc.start]:#04x} at offset {exc.start})") from None
    kind = "JSON" if path.suffix.lower() == ".json" else "YAML"
    try:
        data = json.loads(text) if kind == "JSON" else yaml.load(text, Loader=_Loader)
    except (json.JSONDecodeError, yaml.YAMLError, RecursionError) as exc:
        raise ScenarioError(f"{path}: not valid {kind}: {exc}") from None
    return scenario_from_dict(data, str(path), vehicle, footprint, lenient)


def save_scenario(scenario: Scenario, path: str | Path) -> Path:
    """Write a scenario as YAML (``.yaml``/``.yml``) or JSON (``.json``)."""
    path = Path(path)
    data = scenario.to_dict()
    if path.suffix.lower() == ".json":
        path.write_text(json.dumps(data, indent=1))
    elif path.suffix.lower() in (".yaml", ".yml"):
        path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
    else:
        raise ScenarioError(f"{path}: unknown scenario file type; valid: .yaml, .yml, .json")
    return path
