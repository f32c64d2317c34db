"""Write the hand-made scenario files in this folder: roadways the generator does not make.

    python scenarios/make_scenarios.py

Each layout is drawn here from its own centre lines (not with ``mine_nav_env``'s generator):
drifts of a given width are unions of buffered centre lines, slashed corners are a closing of
that area (rock corners at junctions cut back to a radius), and the route is a centre line with
circular arcs through the turns. ``load_scenario`` validates every file written.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely
import yaml
from shapely.geometry import LineString
from shapely.ops import unary_union

HERE = Path(__file__).resolve().parent


def drift(points: list[tuple[float, float]], width: float) -> shapely.Geometry:
    return LineString(points).buffer(width / 2.0, cap_style="flat", join_style="round")


def arc(start: tuple[float, float], heading_deg: float, radius: float, turn_deg: float, step: float = 0.5):
    """Points of a circular arc from ``start`` at ``heading_deg``, turning ``turn_deg`` (left +)."""
    h, sign = math.radians(heading_deg), 1.0 if turn_deg > 0 else -1.0
    cx, cy = start[0] - sign * radius * math.sin(h), start[1] + sign * radius * math.cos(h)
    a0 = h - sign * math.pi / 2
    n = max(2, math.ceil(abs(math.radians(turn_deg)) * radius / step))
    return [
        (
            cx + radius * math.cos(a0 + math.radians(turn_deg) * k / n),
            cy + radius * math.sin(a0 + math.radians(turn_deg) * k / n),
        )
        for k in range(1, n + 1)
    ]


def ahead(p: tuple[float, float], heading_deg: float, length: float) -> tuple[float, float]:
    h = math.radians(heading_deg)
    return p[0] + length * math.cos(h), p[1] + length * math.sin(h)


def write(name: str, area: shapely.Geometry, route: list, junctions=(), roughness=None, width=None, note="") -> None:
    area = shapely.simplify(area, 0.02)
    assert area.geom_type == "Polygon", name
    walls = [np.round(shapely.get_coordinates(r), 3).tolist() for r in [area.exterior, *area.interiors]]
    data = {"name": name, "walls": walls, "route": np.round(np.array(route), 3).tolist()}
    if junctions:
        data["junctions"] = [{"s": round(s, 2), "command": c} for s, c in junctions]
    if roughness:
        data["roughness"] = roughness
    if width:
        data["width"] = width
    text = f"# {note}\n# written by scenarios/make_scenarios.py\n" + yaml.safe_dump(
        data, sort_keys=False, default_flow_style=None
    )
    (HERE / f"{name}.yaml").write_text(text)


def length_to(route: list, point: tuple[float, float]) -> float:
    """Arc length along the route to its vertex nearest ``point``."""
    r = np.array(route)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(r, axis=0).T))])
    return float(s[np.argmin(np.hypot(*(r - point).T))])


def y_junction(
    name: str, angle: float, take: bool, width: float = 5.0, note: str = "", cut: float = 3.0, radius: float = 14.0
) -> None:
    """A drift along x with a branch leaving at ``angle`` deg (left +) at x = 40, its rock corners
    cut back to ``cut`` m; the route takes it (on a ``radius`` m arc) or not."""
    fork = (40.0, 0.0)
    branch_end = ahead(fork, angle, 35.0)
    area = unary_union([drift([(-8, 0), (90, 0)], width), drift([fork, branch_end], width)])
    area = area.buffer(cut).buffer(-cut)  # the fork's rock corner cut back
    if take:
        lead = radius * math.tan(math.radians(abs(angle)) / 2)
        route = [(0.0, 0.0), (fork[0] - lead, 0.0)]
        route += arc(route[-1], 0.0, radius, angle)
        route += [ahead(route[-1], angle, 20.0)]
        command = "left" if angle > 0 else "right"
    else:
        route, command = [(0.0, 0.0), (80.0, 0.0)], "straight"
    write(name, area, route, [(length_to(route, fork), command)], width=width, note=note)


def turn_at_origin(
    name: str, area: shapely.Geometry, turn: float, radius: float, width: float, note: str, run_out: float = 22.0
) -> None:
    """Write ``area`` with a route along x from (-32, 0) that turns ``turn`` deg (left +) on a
    ``radius`` m arc into a drift through the origin, then runs ``run_out`` m along it."""
    lead = radius * math.tan(math.radians(abs(turn)) / 2)
    route = [(-32.0, 0.0), (-lead, 0.0)]
    route += arc(route[-1], 0.0, radius, turn)
    route += [ahead(route[-1], turn, run_out)]
    write(name, area, route, [(length_to(route, (0.0, 0.0)), "left" if turn > 0 else "right")], width=width, note=note)


def crosscut(name: str, turn: float, width: float, slash: float, radius: float, note: str) -> None:
    """Two drifts crossing at the origin, corners slashed by ``slash`` m; the route turns ``turn`` deg."""
    area = unary_union([drift([(-40, 0), (30, 0)], width), drift([(0, -40), (0, 40)], width)])
    turn_at_origin(name, area.buffer(slash).buffer(-slash), turn, radius, width, note)


def oblique_crossing(name: str, turn: float, width: float, slash: float, radius: float, note: str) -> None:
    """A drift along x crossed at the origin by one at ``turn`` deg to it, corners slashed by
    ``slash`` m; the route turns ``turn`` deg into it."""
    crossing = drift([ahead((0.0, 0.0), turn, -30.0), ahead((0.0, 0.0), turn, 40.0)], width)
    area = unary_union([drift([(-40, 0), (30, 0)], width), crossing])
    turn_at_origin(name, area.buffer(slash).buffer(-slash), turn, radius, width, note)


def t_junction(name: str, turn: float, width: float, slash: float, radius: float, note: str) -> None:
    """A drift along x ending in a T at a crossing drift along y, corners slashed by ``slash`` m;
    the route turns ``turn`` deg (+-90) into the crossing drift."""
    area = unary_union([drift([(-40, 0), (0, 0)], width), drift([(0, -40), (0, 40)], width)])
    turn_at_origin(name, area.buffer(slash).buffer(-slash), turn, radius, width, note, run_out=25.0)


def main() -> None:
    y_junction("y_left_40", 40.0, True, note="Y-junction: a branch leaves at 40 deg to the left; the route takes it")
    y_junction("y_right_50", -50.0, True, note="Y-junction: a branch leaves at 50 deg to the right; the route takes it")
    # offset herringbone: drawpoints at 60 deg, staggered on the two sides every 15 m; the route goes straight on
    pieces = [drift([(-8, 0), (100, 0)], 5.0)]
    junctions = []
    for k, x in enumerate(range(20, 90, 15)):
        side = 1 if k % 2 == 0 else -1
        pieces.append(drift([(x, 0), ahead((x, 0), side * 60.0, 12.0)], 4.5))
        junctions.append((float(x), "straight"))
    area = unary_union(pieces).buffer(1.5).buffer(-1.5)
    write("herringbone", area, [(0.0, 0.0), (92.0, 0.0)], junctions, width=5.0,
          note="offset herringbone: 60 deg drawpoints staggered every 15 m on the two sides; straight through")  # fmt: skip
    crosscut("crosscut_slashed_right", -90.0, 5.0, 4.0, 8.0, "a crosscut with its corners slashed by 4 m; turn right")
    crosscut(
        "crosscut_slashed_left_narrow", 90.0, 4.5, 6.0, 8.0, "4.5 m drifts crossing, corners slashed by 6 m; turn left"
    )
    # a narrow, rough drift with a gentle bend
    route = [(0.0, 0.0), (25.0, 0.0), *arc((25.0, 0.0), 0.0, 40.0, 20.0)]
    route += [ahead(route[-1], 20.0, 25.0)]
    write("narrow_rough", drift([(-8.0, 0.0), *route[1:], ahead(route[-1], 20.0, 8.0)], 4.2), route,
          roughness={"sigma": 0.15, "correlation_length": 1.5, "seed": 3}, width=4.2,
          note="a 4.2 m drift with 0.15 m rough walls and a gentle 20 deg bend")  # fmt: skip
    # an S-bend: reverse curves of 14 m radius
    route = [(0.0, 0.0), (15.0, 0.0), *arc((15.0, 0.0), 0.0, 14.0, 60.0)]
    route += arc(route[-1], 60.0, 14.0, -60.0)
    route += [ahead(route[-1], 0.0, 20.0)]
    write("s_bend", drift([(-8.0, 0.0), *route[1:], ahead(route[-1], 0.0, 8.0)], 5.0), route, width=5.0,
          note="an S-bend: 60 deg left then 60 deg right, 14 m radius")  # fmt: skip
    # a wide turn: a 6.5 m drift turning 120 deg on a 25 m radius
    route = [(0.0, 0.0), (15.0, 0.0), *arc((15.0, 0.0), 0.0, 25.0, 120.0)]
    route += [ahead(route[-1], 120.0, 20.0)]
    write("wide_turn", drift([(-8.0, 0.0), *route[1:], ahead(route[-1], 120.0, 8.0)], 6.5), route, width=6.5,
          note="a wide turn: a 6.5 m drift turning 120 deg left on a 25 m radius")  # fmt: skip
    # a dog-leg: left into a crosscut, 30 m on, right into a parallel drift (closely spaced junctions)
    crosscut_area = [
        drift([(-40, 0), (20, 0)], 5.0),
        drift([(0, -10), (0, 40)], 5.0),
        drift([(-20, 30), (50, 30)], 5.0),
    ]
    area = unary_union(crosscut_area).buffer(5.0).buffer(-5.0)
    route = [(-32.0, 0.0), (-8.0, 0.0), *arc((-8.0, 0.0), 0.0, 8.0, 90.0)]
    route += [(0.0, 22.0), *arc((0.0, 22.0), 90.0, 8.0, -90.0), (40.0, 30.0)]
    turns = [(length_to(route, (0.0, 0.0)), "left"), (length_to(route, (0.0, 30.0)), "right")]
    note = "a dog-leg: left into a crosscut, then right into a parallel drift 30 m on; corners slashed 5 m"
    write("dog_leg", area, route, turns, width=5.0, note=note)

    # written after the PID's junction turn was tuned, and kept out of its tuning
    y_junction("y_left_60_narrow", 60.0, True, width=4.8, cut=6.0, radius=10.0,
               note="Y-junction in a 4.8 m drift, corners cut back 6 m: a branch leaves at 60 deg to the left; the route takes it")  # fmt: skip
    oblique_crossing("crossing_oblique_right_70", -70.0, 5.0, 4.0, 8.0,
                     "a drift crossed at 70 deg, corners slashed by 4 m; turn right into it")  # fmt: skip
    t_junction("t_junction_right", -90.0, 5.0, 4.0, 8.0, "a drift ending in a T, corners slashed by 4 m; turn right")

    from mine_nav_env import load_scenario

    for path in sorted(HERE.glob("*.yaml")):
        load_scenario(path)
        print(f"{path.name}: valid")


if __name__ == "__main__":
    main()
