"""Write ``level_3_plan.dxf``, a small mine plan as CAD software exports it, and the scenario
file ``level_3_plan.yaml`` that drives through it.

The drawing is in millimetres ($INSUNITS 4). Layer DRIVES holds the walls: bulged LWPOLYLINEs
for a 5 m drift that bends 60 degrees left on a 15 m radius, LINEs for its closed ends, and a
crosscut stub on the right ending in an ARC. Layer CENTRELINE holds the route, one bulged
LWPOLYLINE. Run from the repository root: ``python scenarios/make_sample_plan.py``.
"""

import math
from pathlib import Path

import ezdxf
import yaml

HERE = Path(__file__).parent
MM = 1000.0
BEND = math.radians(60.0)
BULGE = math.tan(BEND / 4.0)  # a 60 degree arc between two vertices, counter-clockwise


def offset_line(offset: float, tail: float) -> list[tuple[float, float, float]]:
    """(x, y, bulge) vertices, m: the centreline shifted ``offset`` m to the left (15 m bend radius)."""
    r = 15.0 - offset
    end = (40.0 + r * math.sin(BEND), 15.0 - r * math.cos(BEND))
    far = (end[0] + tail * math.cos(BEND), end[1] + tail * math.sin(BEND))
    return [(-8.0 if offset else 0.0, offset, 0.0), (40.0, offset, BULGE), (*end, 0.0), (*far, 0.0)]


def main() -> None:
    doc = ezdxf.new("R2010", units=4)  # millimetres
    doc.layers.add("DRIVES")
    doc.layers.add("CENTRELINE")
    msp = doc.modelspace()

    def mm(points):
        return [(x * MM, y * MM, b) for x, y, b in points]

    left = offset_line(2.5, 30.0)
    right = offset_line(-2.5, 30.0)
    right_before, right_after = [(-8.0, -2.5, 0.0), (17.5, -2.5, 0.0)], [(22.5, -2.5, 0.0), *right[1:]]
    attribs = {"layer": "DRIVES"}
    msp.add_lwpolyline(mm(left), format="xyb", dxfattribs=attribs)
    msp.add_lwpolyline(mm(right_before), format="xyb", dxfattribs=attribs)
    msp.add_lwpolyline(mm(right_after), format="xyb", dxfattribs=attribs)
    msp.add_line((-8.0 * MM, 2.5 * MM), (-8.0 * MM, -2.5 * MM), dxfattribs=attribs)  # the drift's closed start
    msp.add_line((left[-1][0] * MM, left[-1][1] * MM), (right[-1][0] * MM, right[-1][1] * MM), dxfattribs=attribs)
    msp.add_lwpolyline(mm([(17.5, -2.5, 0.0), (17.5, -14.5, 0.0)]), format="xyb", dxfattribs=attribs)  # the crosscut
    msp.add_lwpolyline(mm([(22.5, -2.5, 0.0), (22.5, -14.5, 0.0)]), format="xyb", dxfattribs=attribs)
    msp.add_arc((20.0 * MM, -14.5 * MM), 2.5 * MM, 180.0, 360.0, dxfattribs=attribs)  # its rounded face
    msp.add_lwpolyline(mm(offset_line(0.0, 18.0)), format="xyb", dxfattribs={"layer": "CENTRELINE"})
    doc.saveas(HERE / "level_3_plan.dxf")

    scenario = {
        "name": "level_3_plan",
        "plan": {"file": "level_3_plan.dxf", "walls_layer": "DRIVES", "route_layer": "CENTRELINE"},
        "junctions": [{"s": 20.0, "command": "straight"}],
        "width": 5.0,
    }
    text = "# a DXF mine plan (millimetres): a 60 deg bend and a crosscut passed straight\n"
    text += "# written by scenarios/make_sample_plan.py\n" + yaml.safe_dump(scenario, sort_keys=False)
    (HERE / "level_3_plan.yaml").write_text(text)


if __name__ == "__main__":
    main()
