"""DXF mine plans: drawings written with ezdxf here, read back as scenarios."""

import math
import warnings
from pathlib import Path

import ezdxf
import numpy as np
import pytest
import yaml

from mine_nav_env import MineNavEnv, PlanConfig, ScenarioError, load_scenario, read_plan

SAMPLE = Path(__file__).parents[1] / "scenarios" / "level_3_plan.yaml"


def _drift(path: Path, units: int = 6, scale: float = 1.0, extra=None) -> Path:
    """A 5 m straight drift, 60 m long: walls as two LWPOLYLINEs and two LINE ends, the route a LINE."""
    doc = ezdxf.new("R2010", units=units)
    msp = doc.modelspace()
    w = {"layer": "WALLS"}
    msp.add_lwpolyline([(-8 * scale, 2.5 * scale), (60 * scale, 2.5 * scale)], dxfattribs=w)
    msp.add_lwpolyline([(-8 * scale, -2.5 * scale), (60 * scale, -2.5 * scale)], dxfattribs=w)
    msp.add_line((-8 * scale, 2.5 * scale), (-8 * scale, -2.5 * scale), dxfattribs=w)
    msp.add_line((60 * scale, 2.5 * scale), (60 * scale, -2.5 * scale), dxfattribs=w)
    msp.add_line((0, 0), (50 * scale, 0), dxfattribs={"layer": "ROUTE"})
    if extra:
        extra(msp)
    doc.saveas(path)
    return path


def test_a_straight_drift_in_metres(tmp_path: Path) -> None:
    s = load_scenario(_drift(tmp_path / "drift.dxf"))
    assert s.name == "drift" and s.start == (0.0, 0.0, 0.0)
    np.testing.assert_allclose(s.route, [[0, 0], [50, 0]])
    ys = sorted({round(float(y), 6) for w in s.walls for y in w[:, 1]})
    assert ys == [-2.5, 2.5]


def test_millimetres_are_read_as_metres_and_units_can_be_overridden(tmp_path: Path) -> None:
    s = load_scenario(_drift(tmp_path / "mm.dxf", units=4, scale=1000.0))
    np.testing.assert_allclose(s.route, [[0, 0], [50, 0]])
    # the same drawing declared in metres but drawn in mm: the override says what the numbers are
    s = load_scenario(_drift(tmp_path / "wrong.dxf", units=6, scale=1000.0), units="mm")
    np.testing.assert_allclose(s.route[-1], [50, 0])


def test_a_junction_with_arcs_and_a_bulged_polyline_is_flattened_within_the_tolerance(tmp_path: Path) -> None:
    """A bulged LWPOLYLINE segment (90 deg, radius 10 m about (0, 10)) and a CIRCLE-free ARC: every
    flattened vertex lies on its arc, and no chord strays farther than the tolerance from it."""
    path = tmp_path / "bend.dxf"
    doc = ezdxf.new("R2010", units=6)
    msp = doc.modelspace()
    bulge = math.tan(math.radians(90) / 4)
    msp.add_lwpolyline([(0, 0, bulge), (10, 10, 0)], format="xyb", dxfattribs={"layer": "WALLS"})
    msp.add_arc((0, 10), 5.0, 270, 360, dxfattribs={"layer": "WALLS"})
    msp.add_line((-5, 2), (-5, 8), dxfattribs={"layer": "ROUTE"})
    doc.saveas(path)
    tol = 0.02
    plan = read_plan(path, PlanConfig(tolerance=tol))
    for wall, radius in zip(plan["walls"], (10.0, 5.0), strict=True):
        pts = np.array(wall)
        r = np.hypot(pts[:, 0], pts[:, 1] - 10.0)
        mids = (pts[1:] + pts[:-1]) / 2
        sag = radius - np.hypot(mids[:, 0], mids[:, 1] - 10.0)
        assert np.abs(r - radius).max() <= tol and np.abs(sag).max() <= tol and len(pts) > 4
        assert np.allclose(pts[0], [0, 0] if radius == 10 else [0, 5]) or np.allclose(pts[-1], [0, 0])


def test_the_shipped_sample_plan_loads_through_its_yaml_and_drives() -> None:
    s = load_scenario(SAMPLE)
    assert s.name == "level_3_plan" and [j.command.name for j in s.junctions] == ["STRAIGHT"]
    env = MineNavEnv(scenario=str(SAMPLE))
    _, info = env.reset(seed=0)
    assert not info["collision"] and info["distance_to_goal"] > 70.0


def test_a_missing_layer_lists_the_layers_present(tmp_path: Path) -> None:
    path = _drift(tmp_path / "d.dxf")
    with pytest.raises(ScenarioError, match=r"d\.dxf: no layer 'DRIVES'; layers present: \['0', .*'ROUTE', 'WALLS'\]"):
        load_scenario(path, walls_layer="DRIVES")


def test_an_empty_layer_a_two_route_layer_and_a_route_through_a_wall(tmp_path: Path) -> None:
    path = tmp_path / "empty.dxf"
    doc = ezdxf.new()
    doc.layers.add("WALLS")
    doc.modelspace().add_line((0, 0), (1, 0), dxfattribs={"layer": "ROUTE"})
    doc.saveas(path)
    with pytest.raises(ScenarioError, match=r"layer 'WALLS' has no .* entities"):
        load_scenario(path)
    two = _drift(tmp_path / "two.dxf", extra=lambda m: m.add_line((0, 1), (9, 1), dxfattribs={"layer": "ROUTE"}))
    with pytest.raises(ScenarioError, match=r"must hold one polyline .* found 2"):
        load_scenario(two)
    crossing = _drift(
        tmp_path / "cross.dxf", extra=lambda m: m.add_line((30, 3), (30, -3), dxfattribs={"layer": "WALLS"})
    )
    with pytest.raises(ScenarioError, match=r"cross\.dxf: field 'route' crosses a wall") as err:
        load_scenario(crossing)
    assert err.value.wall is not None and err.value.wall[0] == pytest.approx(30.0)


def test_unsupported_entities_are_skipped_with_a_count(tmp_path: Path) -> None:
    def text(msp) -> None:
        msp.add_text("DRIVE 3", dxfattribs={"layer": "WALLS"})
        msp.add_text("PILLAR", dxfattribs={"layer": "WALLS"})
        msp.add_point((5, 5), dxfattribs={"layer": "WALLS"})

    path = _drift(tmp_path / "notes.dxf", extra=text)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = load_scenario(path)
    assert len(s.walls) == 4
    assert any("skipped 1 POINT, 2 TEXT" in str(w.message) for w in caught)


def test_a_yaml_scenario_points_at_a_plan_relative_to_itself(tmp_path: Path) -> None:
    (tmp_path / "plans").mkdir()
    _drift(tmp_path / "plans" / "d.dxf")
    spec = {"plan": {"file": "plans/d.dxf"}, "junctions": [], "start": {"x": 2, "y": 0, "heading_deg": 0}}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(spec))
    assert load_scenario(tmp_path / "s.yaml").start == (2.0, 0.0, 0.0)
    spec["walls"] = [[[0, 0], [1, 1]]]
    (tmp_path / "both.yaml").write_text(yaml.safe_dump(spec))
    with pytest.raises(
        ScenarioError, match=r"both\.yaml: field 'plan' gives the walls and the route: remove \['walls'\]"
    ):
        load_scenario(tmp_path / "both.yaml")
    (tmp_path / "gone.yaml").write_text(yaml.safe_dump({"plan": {"file": "nowhere.dxf"}}))
    with pytest.raises(ScenarioError, match=r"gone\.yaml: field 'plan' names a plan that cannot be read"):
        load_scenario(tmp_path / "gone.yaml")
    (tmp_path / "badkey.yaml").write_text(yaml.safe_dump({"plan": {"file": "plans/d.dxf", "layer": "X"}}))
    with pytest.raises(ScenarioError, match=r"unknown option\(s\) \['layer'\]; valid options: \['walls_layer'"):
        load_scenario(tmp_path / "badkey.yaml")


def test_plan_keywords_are_refused_for_yaml_files(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text("walls: []\n")
    with pytest.raises(ScenarioError, match="apply to DXF plans"):
        load_scenario(tmp_path / "s.yaml", walls_layer="X")


def test_a_corrupt_dxf_is_a_scenario_error(tmp_path: Path) -> None:
    (tmp_path / "bad.dxf").write_text("0\nSECTION\n2\nNONSENSE\n")
    with pytest.raises(ScenarioError, match=r"bad\.dxf: not a valid DXF file"):
        load_scenario(tmp_path / "bad.dxf")


def test_a_chamber_with_a_circle_pillar_a_spline_wall_and_a_2d_polyline(tmp_path: Path) -> None:
    """Every entity type the reader takes: CIRCLE (a pillar), SPLINE, old-style POLYLINE with a
    bulge, in centimetres; each comes back as one flattened wall in metres."""
    path = tmp_path / "chamber.dxf"
    doc = ezdxf.new("R2010", units=5)  # centimetres
    msp = doc.modelspace()
    w = {"layer": "WALLS"}
    msp.add_circle((2000, 0), 150, dxfattribs=w)
    msp.add_spline([(0, 500), (1000, 800), (2000, 700), (3000, 500)], dxfattribs=w)
    msp.add_polyline2d([(0, -500, 0, 0, 0.5), (3000, -500)], format="xyseb", dxfattribs=w)
    msp.add_line((500, 0), (1500, 0), dxfattribs={"layer": "ROUTE"})
    doc.saveas(path)
    plan = read_plan(path, PlanConfig(tolerance=0.01))
    circle, spline, polyline = (np.array(wall) for wall in plan["walls"])
    np.testing.assert_allclose(np.hypot(circle[:, 0] - 20.0, circle[:, 1]), 1.5, atol=0.01)
    np.testing.assert_allclose(circle[0], circle[-1])  # a closed outline
    np.testing.assert_allclose(spline[[0, -1]], [[0, 5], [30, 5]], atol=1e-6)
    assert spline[:, 1].max() > 6.5
    # bulge 0.5 (a 106 deg arc) bows the segment from (0, -5) to (30, -5) to the right of its direction
    assert polyline[:, 1].min() < -5.0 - 0.2 * 30 and np.allclose(polyline[[0, -1]], [[0, -5], [30, -5]])
    np.testing.assert_allclose(plan["route"], [[5, 0], [15, 0]])
