"""No input crashes a run: arbitrary scenario documents and DXF plans, from the file through reset and
50 PID steps. The only exception ever raised is ``ScenarioError``, and every observation is finite."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agents import PIDFollower
from mine_nav_env import ENV_ID, ScenarioError, scenario_from_dict

FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
MANY = settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])

coord = st.floats(-200.0, 200.0, allow_nan=False)


@st.composite
def drift(draw: st.DrawFn) -> dict:
    """A drift of random width and length, maybe bent, its route with repeated, collinear,
    near-duplicate or reversed vertices, far off the origin or not, and maybe junctions."""
    width = draw(st.floats(2.0, 9.0))
    length = draw(st.floats(5.0, 120.0))
    bend = math.radians(draw(st.floats(-120.0, 120.0)))
    origin = np.array(draw(st.sampled_from([(0.0, 0.0), (1e5, -3e4), (-2e6, 7e5), (1e-3, 1e-3)])))
    split = draw(st.floats(0.2, 0.8)) * length
    heading2 = bend
    centre = [np.zeros(2), np.array([split, 0.0])]
    centre.append(centre[1] + (length - split) * np.array([math.cos(heading2), math.sin(heading2)]))
    left, right = [], []
    for k, p in enumerate(centre):
        h = 0.0 if k == 0 else (heading2 if k == 2 else 0.5 * heading2)
        n = np.array([-math.sin(h), math.cos(h)]) * width / 2.0
        left.append(p + n)
        right.append(p - n)
    walls = [np.array(left) + origin, np.array(right) + origin]
    if draw(st.booleans()):  # closed ends
        walls.append(np.array([left[0], right[0]]) + origin)
        walls.append(np.array([left[-1], right[-1]]) + origin)
    route = [centre[0] + [1.0, 0.0], centre[1], centre[2] - 1.0 * np.array([math.cos(heading2), math.sin(heading2)])]
    kind = draw(st.sampled_from(["plain", "repeated", "collinear", "near", "reversed", "zero"]))
    if kind == "repeated":
        route.insert(1, route[1].copy())
    elif kind == "collinear":
        route.insert(1, 0.5 * (route[0] + route[1]))
    elif kind == "near":
        route.insert(2, route[1] + draw(st.floats(1e-12, 1e-3)))
    elif kind == "reversed":
        route = route[::-1]
    elif kind == "zero":
        route = [route[0], route[0].copy()]
    doc = {"walls": [w.tolist() for w in walls], "route": (np.array(route) + origin).tolist()}
    if draw(st.booleans()):
        s = draw(st.floats(-50.0, 200.0))
        doc["junctions"] = [{"s": s, "command": draw(st.sampled_from(["left", "straight", "right"]))}]
    if draw(st.booleans()):
        x, y = (np.array(route[0]) + origin).tolist()
        doc["start"] = {
            "x": x + draw(st.floats(-2, 2)),
            "y": y + draw(st.floats(-2, 2)),
            "heading_deg": draw(st.floats(-360, 360)),
        }
    if draw(st.booleans()):
        doc["roughness"] = {
            "sigma": draw(st.floats(0.0, 0.3)),
            "correlation_length": draw(st.floats(0.1, 5.0)),
            "seed": 1,
        }
    return doc


@st.composite
def soup(draw: st.DrawFn) -> dict:
    """Random wall segments, self-touching polylines and routes anywhere."""
    walls = draw(st.lists(st.lists(st.tuples(coord, coord), min_size=2, max_size=6), min_size=1, max_size=8))
    if draw(st.booleans()) and walls:
        walls[0] = [*walls[0], walls[0][0]]  # closed, touching itself
    route = draw(st.lists(st.tuples(coord, coord), min_size=2, max_size=6))
    return {"walls": [list(map(list, w)) for w in walls], "route": [list(p) for p in route]}


def drives(doc: dict, steps: int = 50) -> None:
    """Load ``doc``; if it loads, reset and drive the PID ``steps`` steps: only ``ScenarioError`` escapes."""
    try:
        scenario = scenario_from_dict(doc, "<fuzz>")
    except ScenarioError:
        return
    env = gym.make(ENV_ID, scenario=scenario, observation="both")
    pid = PIDFollower.for_env(env)
    obs, info = env.reset(seed=0)
    pid.reset()
    for _ in range(steps):
        assert np.isfinite(obs["edges"]).all() and np.isfinite(obs["scan"]).all()
        obs, reward, term, trunc, info = env.step(pid.act(obs))
        assert math.isfinite(reward) and math.isfinite(info["progress"])
        if term or trunc:
            obs, info = env.reset()
            pid.reset()


@FAST
@given(drift())
def test_drift_documents_load_reset_and_drive_or_raise_scenario_errors(doc: dict) -> None:
    drives(doc)


@FAST
@given(soup())
def test_wall_soups_load_reset_and_drive_or_raise_scenario_errors(doc: dict) -> None:
    drives(doc, steps=10)


@pytest.mark.slow
@MANY
@given(st.one_of(drift(), soup()))
def test_many_documents_load_reset_and_drive_or_raise_scenario_errors(doc: dict) -> None:
    drives(doc)


@st.composite
def plan(draw: st.DrawFn) -> tuple[list, list, str]:
    """A DXF entity soup for the walls layer and a route polyline, with an $INSUNITS code."""
    ents = []
    for _ in range(draw(st.integers(1, 6))):
        kind = draw(st.sampled_from(["line", "zero_line", "lwpoly", "bulge", "arc", "zero_arc", "circle", "closed"]))
        a, b = (draw(coord), draw(coord)), (draw(coord), draw(coord))
        ents.append((kind, a, b, draw(st.floats(-3.0, 3.0)), draw(st.floats(0.0, 30.0))))
    route = [(draw(coord), draw(coord)) for _ in range(draw(st.integers(2, 5)))]
    if draw(st.booleans()):
        route.insert(1, route[0])  # a vertex written twice
    return ents, route, draw(st.sampled_from(["0", "1", "4", "6", "99"]))


def _write_plan(path: Path, ents: list, route: list, units: str) -> None:
    import ezdxf

    doc = ezdxf.new()
    doc.header["$INSUNITS"] = int(units)
    msp = doc.modelspace()
    for kind, a, b, bulge, radius in ents:
        layer = {"layer": "WALLS"}
        if kind == "line":
            msp.add_line(a, b, dxfattribs=layer)
        elif kind == "zero_line":
            msp.add_line(a, a, dxfattribs=layer)
        elif kind in ("lwpoly", "closed", "bulge"):
            pts = [(*a, 0, 0, bulge if kind == "bulge" else 0), (*b, 0, 0, 0)]
            msp.add_lwpolyline(pts, format="xyseb", close=kind == "closed", dxfattribs=layer)
        elif kind == "arc":
            msp.add_arc(a, radius, 0, 270, dxfattribs=layer)
        elif kind == "zero_arc":
            msp.add_arc(a, 0.0, 10, 10, dxfattribs=layer)
        else:
            msp.add_circle(a, radius, dxfattribs=layer)
    msp.add_lwpolyline(route, dxfattribs={"layer": "ROUTE"})
    doc.saveas(path)


@FAST
@given(plan())
def test_dxf_entity_soups_load_reset_and_drive_or_raise_scenario_errors(tmp_path_factory, spec: tuple) -> None:
    from mine_nav_env import load_scenario

    path = tmp_path_factory.mktemp("dxf") / "plan.dxf"
    _write_plan(path, *spec)
    try:
        scenario = load_scenario(path, walls_layer="WALLS", route_layer="ROUTE")
    except ScenarioError:
        return
    drives({**scenario.to_dict(), "walls": [w.tolist() for w in scenario.walls]}, steps=10)
