"""Write the test set: hand-made roadways that neither the generator nor ``scenarios/`` lays.

    python scenarios/test/make_test_scenarios.py

These files are the held-out test of issue 40: written before the final training runs, evaluated
once at the end (``python -m agents.evaluate ... --scenario-file scenarios/test/*.yaml``), and not
tuned to afterwards. Each is drawn here from its own centre lines (``scenarios/make_scenarios.py``'s
helpers: buffered centre lines, rock corners cut back by a closing, routes of straights and arcs);
``load_scenario`` validates every file written.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import shapely
from shapely.geometry import Point, Polygon
from shapely.ops import unary_union

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import make_scenarios as ms  # noqa: E402  (the helpers of the validation files, one folder up)

ms.HERE = HERE  # write into this folder


def corners(area: shapely.Geometry, radius: float) -> shapely.Geometry:
    """Rock corners cut back to ``radius`` m (a closing)."""
    return area.buffer(radius).buffer(-radius)


def route_through(*legs: tuple) -> list[tuple[float, float]]:
    """A route from legs: ("go", length), ("arc", radius, turn_deg), starting at (0, 0) heading 0."""
    pts, heading = [(0.0, 0.0)], 0.0
    for leg in legs:
        if leg[0] == "go":
            pts.append(ms.ahead(pts[-1], heading, leg[1]))
        else:
            pts += ms.arc(pts[-1], heading, leg[1], leg[2])
            heading += leg[2]
    return pts


def main() -> None:
    w = 5.0
    # 1. a pillar left standing in a widened drift: the route passes it on the left
    area = ms.drift([(-8, 0), (90, 0)], w).union(Polygon([(30, -6), (55, -6), (55, 6), (30, 6)]).buffer(2.0))
    area = corners(area.difference(Point(42.5, -4.0).buffer(3.0)), 2.0)
    route = route_through(("go", 26.0), ("arc", 14.0, 25.0), ("arc", 14.0, -25.0), ("go", 8.0),
                          ("arc", 14.0, -25.0), ("arc", 14.0, 25.0), ("go", 20.0))  # fmt: skip
    ms.write("pillar_left", area, route, width=w, note="a pillar standing in a widened drift: pass it on the left")

    # 2. a branch off the outside of a curve: the route leaves the curve into it
    curve = route_through(("go", 20.0), ("arc", 25.0, 70.0), ("go", 30.0))
    on_curve = route_through(("go", 20.0), ("arc", 25.0, 30.0))
    route = route_through(("go", 20.0), ("arc", 25.0, 30.0), ("arc", 12.0, -55.0), ("go", 35.0))
    fork = on_curve[-1]
    branch = ms.drift([fork, *route[len(on_curve) :], ms.ahead(route[-1], -25.0, 10.0)], w)
    area = corners(unary_union([ms.drift([(-8, 0), *curve[1:]], w), branch]), 4.0)
    ms.write("branch_off_a_curve_right", area, route, [(ms.length_to(route, fork), "right")], width=w,
             note="a branch leaving the outside of a 25 m curve to the right; the route takes it")  # fmt: skip

    # 3. a staggered crossroads: two T's 12 m apart on opposite sides; turn left into the second
    area = unary_union(
        [ms.drift([(-8, 0), (80, 0)], 6.0), ms.drift([(30, 0), (30, -35)], w), ms.drift([(42, 0), (42, 35)], w)]
    )
    area = corners(area, 5.0)
    route = route_through(("go", 32.0), ("arc", 10.0, 90.0), ("go", 18.0))
    route = [(p[0], p[1]) for p in route]
    ms.write("staggered_crossroads_left", area, route, [(ms.length_to(route, (30.0, 0.0)), "straight"), (ms.length_to(route, (42.0, 0.0)), "left")],
             width=6.0, note="two T-junctions 12 m apart on opposite sides of a 6 m drift: straight past the first, left into the second")  # fmt: skip

    # 4. a 7 m haulage drift with a 4 m drawpoint branch at 65 deg to the left, taken
    area = corners(
        unary_union([ms.drift([(-8, 0), (90, 0)], 7.0), ms.drift([(45, 0), ms.ahead((45, 0), 65, 35)], 4.0)]), 5.0
    )
    lead = 12.0 * math.tan(math.radians(65.0) / 2)
    route = [(0.0, 0.0), (45.0 - lead, 0.0), *ms.arc((45.0 - lead, 0.0), 0.0, 12.0, 65.0)]
    route += [ms.ahead(route[-1], 65.0, 22.0)]
    ms.write("haulage_to_narrow_drawpoint", area, route, [(ms.length_to(route, (45.0, 0.0)), "left")], width=7.0,
             note="a 7 m haulage drift; the route takes a 4 m drawpoint branch leaving at 65 deg")  # fmt: skip

    # 5. a muck bay (a short dead-end bay, 8 m wide) on the right, passed; then a right turn into a crosscut
    area = unary_union([ms.drift([(-8, 0), (95, 0)], 6.0), Polygon([(25, -2), (33, -2), (33, -10), (25, -10)]),
                        ms.drift([(65, 0), (65, -40)], w)])  # fmt: skip
    area = corners(area, 5.0)
    route = route_through(("go", 55.0), ("arc", 10.0, -90.0), ("go", 22.0))
    ms.write("muck_bay_then_right", area, route, [(ms.length_to(route, (65.0, 0.0)), "right")], width=6.0,
             note="a dead-end muck bay on the right, passed; then right into a crosscut")  # fmt: skip

    # 6. a stope whose exit is offset 8 m to the side of its entry
    chamber = Polygon([(20, -9), (50, -9), (50, 9), (20, 9)])
    area = corners(
        unary_union([ms.drift([(-8, 0), (22, 0)], w), chamber, ms.drift([(48, 8 - 2), (90, 8 - 2)], w)]), 2.0
    )
    route = route_through(("go", 22.0), ("arc", 15.0, 36.87), ("arc", 15.0, -36.87), ("go", 36.0))
    ms.write(
        "stope_offset_exit",
        area,
        route,
        [],
        width=w,
        note="a stope chamber whose exit lies 6 m to the left of its entry",
    )

    # 7. a spiral: a curve tightening from 30 m to 12 m radius over 200 deg
    route = route_through(("go", 15.0), ("arc", 30.0, 60.0), ("arc", 20.0, 70.0), ("arc", 12.0, 70.0), ("go", 15.0))
    area = ms.drift([(-8.0, 0.0), *route[1:], ms.ahead(route[-1], 200.0, 8.0)], 5.5)
    ms.write(
        "tightening_spiral", area, route, width=5.5, note="a 5.5 m drift curving 200 deg left, from 30 m to 12 m radius"
    )

    # 8. a three-way fork: branches at 45 deg left, straight on and 40 deg right; the route takes the right one
    fork = (40.0, 0.0)
    area = unary_union(
        [
            ms.drift([(-8, 0), (85, 0)], w),
            ms.drift([fork, ms.ahead(fork, 45, 35)], w),
            ms.drift([fork, ms.ahead(fork, -40, 35)], w),
        ]
    )
    area = corners(area, 3.0)
    lead = 14.0 * math.tan(math.radians(40.0) / 2)
    route = [(0.0, 0.0), (40.0 - lead, 0.0), *ms.arc((40.0 - lead, 0.0), 0.0, 14.0, -40.0)]
    route += [ms.ahead(route[-1], -40.0, 20.0)]
    ms.write("three_way_fork_right", area, route, [(ms.length_to(route, fork), "right")], width=w,
             note="a fork of three: 45 deg left, straight on and 40 deg right; the route takes the right")  # fmt: skip

    # 9. two drifts crossing at 40 deg; the route goes straight on through the acute crossing
    area = corners(
        unary_union(
            [ms.drift([(-8, 0), (85, 0)], w), ms.drift([ms.ahead((40, 0), 40, -45), ms.ahead((40, 0), 40, 45)], w)]
        ),
        3.0,
    )
    ms.write("acute_crossing_straight", area, [(0.0, 0.0), (77.0, 0.0)], [(40.0, "straight")], width=w,
             note="two drifts crossing at 40 deg; straight on through the acute crossing")  # fmt: skip

    # 10. a drift widening from 4.5 m to 7.5 m and narrowing again, its walls very rough
    route = [(0.0, 0.0), (70.0, 0.0)]
    area = Polygon([(-8, -2.25), (20, -2.25), (30, -3.75), (45, -3.75), (55, -2.25), (78, -2.25),
                    (78, 2.25), (55, 2.25), (45, 3.75), (30, 3.75), (20, 2.25), (-8, 2.25)])  # fmt: skip
    ms.write("rough_swelling_drift", area, route, roughness={"sigma": 0.22, "correlation_length": 2.0, "seed": 11},
             width=4.5, note="a 4.5 m drift swelling to 7.5 m and back, with 0.22 m rough walls")  # fmt: skip

    # 11. a bypass: the drift splits around a 20 m pillar; the route takes the right-hand way
    area = unary_union([ms.drift([(-8, 0), (100, 0)], w), ms.drift([(25, 0), (35, -12), (60, -12), (70, 0)], w)])
    area = corners(area, 4.0)
    route = route_through(("go", 22.0), ("arc", 12.0, -50.0), ("arc", 12.0, 50.0), ("go", 12.0),
                          ("arc", 12.0, 50.0), ("arc", 12.0, -50.0), ("go", 18.0))  # fmt: skip
    split = ms.length_to(route, (26.0, -0.5))
    ms.write("bypass_right", area, route, [(split, "right")], width=w,
             note="the drift splits around a pillar 20 m long; the route takes the right-hand way")  # fmt: skip

    # 12. a branch leaving at 110 deg to the left (turning back), from a mined-out turning bay
    bay = Point(42.0, 4.0).buffer(8.0)
    area = corners(
        unary_union([ms.drift([(-8, 0), (80, 0)], w), ms.drift([(45, 0), ms.ahead((45, 0), 110, 40)], w), bay]), 4.0
    )
    lead = 9.0 * math.tan(math.radians(110.0) / 2)
    route = [(0.0, 0.0), (45.0 - lead, 0.0), *ms.arc((45.0 - lead, 0.0), 0.0, 9.0, 110.0)]
    route += [ms.ahead(route[-1], 110.0, 18.0)]
    ms.write("turn_back_110_left", area, route, [(ms.length_to(route, (45.0, 0.0)), "left")], width=w,
             note="a branch leaving at 110 deg to the left (turning back) from a mined-out turning bay; the route takes it")  # fmt: skip

    from mine_nav_env import load_scenario

    for path in sorted(HERE.glob("*.yaml")):
        load_scenario(path)
        print(f"{path.name}: valid")


if __name__ == "__main__":
    main()
