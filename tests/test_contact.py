"""Exact wall contact: rectangle-segment distance, the grid look-up, and a crashed loader stays put."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, box

from mine_nav_env import MineNavEnv, Scenario
from mine_nav_env.sim.contact import ContactModel, segment_box_distance

coord = st.floats(-12.0, 12.0, allow_nan=False)


@settings(deadline=None)
@given(ax=coord, ay=coord, bx=coord, by=coord)
def test_segment_box_distance_matches_shapely(ax: float, ay: float, bx: float, by: float) -> None:
    assume((ax, ay) != (bx, by))
    expected = LineString([(ax, ay), (bx, by)]).distance(box(-5.9, -1.35, 0.0, 1.35))
    assert segment_box_distance(ax, ay, bx, by, -5.9, 0.0, 1.35) == pytest.approx(expected, abs=1e-9)


@settings(deadline=None)
@given(
    x=st.floats(-20.0, 20.0),
    y=st.floats(-20.0, 20.0),
    af=st.floats(-math.pi, math.pi),
    gamma=st.floats(-0.7, 0.7),
)
def test_grid_look_up_equals_brute_force(x: float, y: float, af: float, gamma: float) -> None:
    rng = np.random.default_rng(0)
    segs = rng.uniform(-25.0, 25.0, (300, 4))
    boxes = np.array([[0.0, 4.6, 1.35], [-5.9, 0.0, 1.35]])
    reach = 2.0
    model = ContactModel(segs, boxes, reach)
    brute = math.inf
    for heading, (x0, x1, h) in zip((af, af - gamma), boxes, strict=True):
        c, s = math.cos(heading), math.sin(heading)
        for x1_, y1_, x2_, y2_ in segs:
            u = ((x1_ - x) * c + (y1_ - y) * s, -(x1_ - x) * s + (y1_ - y) * c)
            v = ((x2_ - x) * c + (y2_ - y) * s, -(x2_ - x) * s + (y2_ - y) * c)
            brute = min(brute, segment_box_distance(*u, *v, x0, x1, h))
    expected = brute if brute <= reach else math.inf
    assert model.distance(x, y, af, af - gamma) == pytest.approx(expected, abs=1e-9)


@settings(deadline=None, max_examples=40)
@given(
    poses=st.lists(st.tuples(st.floats(-20.0, 20.0), st.floats(-20.0, 20.0), st.floats(-math.pi, math.pi)), max_size=8),
    limit=st.floats(0.0, 2.0),
)
def test_any_within_is_some_pose_nearer_than_the_limit(poses: list, limit: float) -> None:
    rng = np.random.default_rng(1)
    model = ContactModel(rng.uniform(-25.0, 25.0, (300, 4)), np.array([[0.0, 4.6, 1.35], [-5.9, 0.0, 1.35]]), 2.0)
    xs, ys, headings = (np.array([p[k] for p in poses], dtype=np.float64) for k in range(3))
    expected = any(model.distance(x, y, h, h - 0.3) < limit for x, y, h in zip(xs, ys, headings, strict=True))
    assert model.any_within(xs, ys, headings, headings - 0.3, limit) == expected


def test_crashed_loader_stays_where_it_hit() -> None:
    walls = [[[-8, 2.5], [40, 2.5]], [[-8, -2.5], [40, -2.5]], [[-8, -2.5], [-8, 2.5]], [[20, -3], [20, 3]]]
    # the goal lies beyond where the front end meets the wall: a file would be refused, a Scenario is not
    dead_end = Scenario(tuple(np.array(w, float) for w in walls), np.array([[0.0, 0.0], [16.0, 0.0]]), (0.0, 0.0, 0.0))
    env = MineNavEnv(
        scenario=dead_end, task={"start_lateral_noise": 0.0, "start_heading_noise_deg": 0.0, "goal_tolerance": 0.01}
    )
    env.reset(seed=0)
    action = np.array([0.0, 1.0], dtype=np.float32)
    for _ in range(200):
        _, reward, term, _, info = env.step(action)
        if term:
            break
    assert info["collision"] and reward < -10
    tip = info["pose"][0] + env.config.vehicle.front_overhang
    assert 19.9 - 0.05 <= tip <= 19.9 + 0.25, "contact within one sub-step of travel of the wall face"
    assert info["clearance"] < 0.1
    _, _, _, _, after = env.step(action)
    assert after["pose"] == info["pose"], "later steps leave it where it hit"
