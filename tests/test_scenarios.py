import dataclasses
import itertools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from mine_nav_env import ENV_ID, FAMILIES, Command, RoadwayConfig, ScenarioError, generate, load_scenario, save_scenario
from mine_nav_env.sim.geometry import point_segment_distance, polylines_to_segments, segments_intersect

GOOD = {
    "name": "drift-a",
    "walls": [[[0, 2.5], [60, 2.5]], [[0, -2.5], [60, -2.5]]],
    "route": [[2, 0], [58, 0]],
    "start": {"x": 2, "y": 0, "heading_deg": 0},
    "roughness": {"sigma": 0.05, "correlation_length": 1.0, "seed": 0},
}


def _write(tmp_path: Path, data: object, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(data) if name.endswith(".json") else yaml.safe_dump(data))
    return p


@pytest.mark.parametrize("name", ["s.yaml", "s.json"])
def test_load_good_file_yaml_and_json(tmp_path: Path, name: str) -> None:
    sc = load_scenario(_write(tmp_path, GOOD, name))
    assert sc.name == "drift-a" and len(sc.walls) == 2
    assert sc.start == (2.0, 0.0, 0.0)
    assert sc.roughness is not None and sc.roughness.sigma == 0.05


def test_default_start_faces_second_route_point(tmp_path: Path) -> None:
    data = {k: v for k, v in GOOD.items() if k != "start"}
    data["route"] = [[2, 0], [2, 1]]
    data["walls"] = [[[-2.5, -10], [-2.5, 10]], [[2.5 + 4, -10], [2.5 + 4, 10]]]
    sc = load_scenario(_write(tmp_path, data))
    assert sc.start[2] == pytest.approx(math.pi / 2)


def test_save_and_load_round_trip(tmp_path: Path) -> None:
    sc = generate("intersection", np.random.default_rng(4))
    for suffix in (".yaml", ".json"):
        back = load_scenario(save_scenario(sc, tmp_path / f"x{suffix}"))
        assert len(back.walls) == len(sc.walls)
        np.testing.assert_allclose(back.route, sc.route, atol=1e-6)
        assert [j.command for j in back.junctions] == [j.command for j in sc.junctions]
        np.testing.assert_allclose(back.wall_segments(), sc.wall_segments(), atol=1e-5)


BAD = [
    ({k: v for k, v in GOOD.items() if k != "route"}, "'route' is missing"),
    ({**GOOD, "walls": [[[0, 2.5]], [[0, -2.5], [60, -2.5]]]}, "'walls[0]' must be a list of at least two"),
    ({**GOOD, "walls": [[[0, "a"], [60, 2.5]]]}, "'walls[0][0]' coordinates must be numbers"),
    ({**GOOD, "walls": [[[0, float("nan")], [60, 2.5]]]}, "'walls[0][0]' coordinates must be finite"),
    ({**GOOD, "route": [[2, 0], [float("inf"), 0]]}, "'route[1]' coordinates must be finite"),
    ({**GOOD, "start": {"x": 2, "y": 2.4, "heading_deg": 0}}, "'start' lies 0.100 m from a wall (at least 1.0 m)"),
    (
        {**GOOD, "start": {"x": 30, "y": 1.5, "heading_deg": 0}, "walls": [[[0, 5], [60, 5]], [[0, -5], [60, -5]]]},
        "'start' is off the route: 1.50 m from it (at most 1.0 m)",
    ),
    ({**GOOD, "route": [[2, 0], [30, 4], [58, 0]]}, "route segment 0 crosses wall segment 0 (counted from 0)"),
    (
        {**GOOD, "start": {"x": 5, "y": 0, "heading_deg": 180}},
        "'start.heading_deg' is 180 deg, 180 deg off the route's heading there (0.0 deg)",
    ),
    ({**GOOD, "walls": [[[0, 2.5], [0, 2.5]]]}, "'walls' have no length"),
    ({**GOOD, "colour": "red"}, "unknown key(s) ['colour']"),
    ({**GOOD, "start": {"x": 2, "y": 0, "yaw": 0}}, "'start' has unknown key"),
    ({**GOOD, "roughness": {"sigma": 0.5}}, "'roughness'"),
    ([1, 2, 3], "must hold a mapping"),
]


@pytest.mark.parametrize(("data", "message"), BAD)
def test_bad_files_give_one_clear_error(tmp_path: Path, data: object, message: str) -> None:
    path = _write(tmp_path, data)
    with pytest.raises(ScenarioError, match=re.escape(message)) as info:
        load_scenario(path)
    assert str(path) in str(info.value), "the error names the file"


def test_missing_file_and_bad_syntax(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "nope.yaml")
    p = tmp_path / "broken.yaml"
    p.write_text("walls: [[[0, 1], [2, 3]]\n  route: {")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(p)


def test_yaml_is_safe_loaded(tmp_path: Path) -> None:
    p = tmp_path / "evil.yaml"
    p.write_text("!!python/object/apply:os.system ['echo hi']\n")
    with pytest.raises(ScenarioError, match=r"evil\.yaml: not valid YAML"):
        load_scenario(p)


@pytest.mark.parametrize("family", FAMILIES)
def test_families_are_reproducible_and_valid(family: str) -> None:
    a = generate(family, np.random.default_rng(11))
    b = generate(family, np.random.default_rng(11))
    np.testing.assert_array_equal(a.wall_segments(), b.wall_segments())
    segs = a.wall_segments(rough=False)
    route = polylines_to_segments([a.route])
    assert not segments_intersect(route, segs).any(), "the route never crosses a wall"
    clearance = point_segment_distance(a.route[::3], segs)
    assert clearance.min() > 1.5, "the route keeps clear of the walls"
    assert point_segment_distance(np.array([a.start[:2]]), segs)[0] > 1.5


@pytest.mark.parametrize(("version", "angles"), [(3, (30, 120)), (4, (20, 135))])
def test_family_properties(version: int, angles: tuple[float, float]) -> None:
    from mine_nav_env import EnvConfig

    roadway = EnvConfig.from_options({}, version).roadway
    rng = np.random.default_rng(0)
    for _ in range(5):
        multi = generate("multi_intersection", rng, roadway)
        assert len(multi.junctions) >= 3
        inter = generate("intersection", rng, roadway)
        assert len(inter.junctions) == 1
        turn = generate("turn", rng, roadway)
        d = np.diff(turn.route, axis=0)
        heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        assert angles[0] - 1 <= abs(math.degrees(heading[-1] - heading[0])) <= angles[1] + 1
    commands = {j.command for _ in range(20) for j in generate("intersection", rng, roadway).junctions}
    assert commands == {Command.LEFT, Command.STRAIGHT, Command.RIGHT}


def _headings(route: np.ndarray) -> np.ndarray:
    d = np.diff(route, axis=0)
    return np.unwrap(np.arctan2(d[:, 1], d[:, 0]))


def test_the_real_mine_families(v3_roadway) -> None:
    rng = np.random.default_rng(0)
    for _ in range(10):
        (y,) = generate("y_junction", rng, v3_roadway).junctions
        (branch,) = y.branches
        assert 30 - 1e-6 <= abs(math.degrees(branch.angle)) <= 150 + 1e-6
        if not branch.taken:  # no bell and no turn: the mouth is the branch's own width
            (mouth,) = y.mouths()
            assert mouth.width == pytest.approx(branch.width / abs(math.sin(branch.angle)), rel=0.05)
        narrow = generate("narrow_rough", rng, v3_roadway)
        assert 4.0 <= narrow.width <= 4.5 and 0.1 <= narrow.roughness.sigma <= 0.2
        assert not narrow.junctions
        bend = _headings(generate("s_bend", rng, v3_roadway).route)
        turning = np.sign(np.diff(bend))[np.abs(np.diff(bend)) > 1e-3]
        assert np.count_nonzero(np.diff(turning)) == 1, "one bend one way, then one the other way"
        close = generate("close_junctions", rng, v3_roadway)
        centres = [j.centre for j in close.junctions]
        assert 2 <= len(centres) <= 4
        assert all(15.0 - 1e-6 <= math.dist(a, b) <= 30.0 + 1e-6 for a, b in itertools.pairwise(centres))
        slashed = generate("slashed_crosscut", rng, v3_roadway)
        assert len(slashed.junctions) == 1 and all(
            abs(b.angle) == pytest.approx(math.pi / 2) for b in slashed.junctions[0].branches
        )


def test_a_slashed_corner_widens_the_mouth_by_its_legs(v3_roadway) -> None:
    from mine_nav_env.sim.generator import _Builder

    for slash in (0.0, 3.0, 6.0):
        b = _Builder(np.random.default_rng(0), 5.0, v3_roadway)
        b.straight(8.0)
        b.junction([(math.pi / 2, 5.0), (-math.pi / 2, 5.0)], take=None, bell=False, slash=slash)
        junction = b.finish("slashed", None).junctions[0]
        # the mouth is measured 0.25 m beyond the drift's wall line, where each 45 deg slash
        # stands back slash - 0.25 m from the corner
        for mouth in junction.mouths():
            assert mouth.width == pytest.approx(5.0 + 2.0 * max(slash - 0.25, 0.0), abs=0.05)


def test_narrow_drifts_are_redrawn_until_the_loader_fits() -> None:
    from mine_nav_env.sim.generator import _FIT_CLEARANCE, _Builder, _loader_fits
    from mine_nav_env.sim.vehicle import VehicleConfig

    vehicle = VehicleConfig()
    wide = generate("straight", np.random.default_rng(0), {"width": 5.0, "roughness": 0.0})
    assert _loader_fits(wide, vehicle)  # 1.15 m each side
    b = _Builder(np.random.default_rng(0), 3.5)
    b.straight(30.0)
    assert (3.5 - vehicle.width) / 2 < _FIT_CLEARANCE and not _loader_fits(b.finish("tight", None), vehicle)
    rng = np.random.default_rng(5)
    assert all(_loader_fits(generate("narrow_rough", rng), vehicle) for _ in range(5))


def test_roadway_width_parameter() -> None:
    sc = generate("straight", np.random.default_rng(0), {"width": 6.5, "roughness": 0.0})
    d = point_segment_distance(sc.route[5:-5], sc.wall_segments())
    assert d.min() == pytest.approx(3.25, abs=1e-6)
    with pytest.raises(ValueError, match="width"):
        RoadwayConfig(width=9.0)
    with pytest.raises(ValueError, match="valid options"):
        generate("spiral", np.random.default_rng(0))


def test_side_branch_straight_sets_how_often_a_side_t_is_passed_straight_on(v3_roadway) -> None:
    """Also on v4's roadways, which are redrawn until the loader fits: the shapes are redrawn for
    the same layout, so the turns, harder to fit, are not passed over for straight-on passes."""

    def straight_share(family: str, p: float | None, roadway: RoadwayConfig, n: int = 200) -> float:
        rng = np.random.default_rng(0)
        config = roadway if p is None else dataclasses.replace(roadway, side_branch_straight=p)
        side_ts = [j for _ in range(n) for j in generate(family, rng, config).junctions if len(j.branches) == 1]
        return np.mean([j.command == Command.STRAIGHT for j in side_ts])

    for family in ("intersection", "multi_intersection"):
        assert straight_share(family, 0.0, v3_roadway) == 0.0 and straight_share(family, 1.0, v3_roadway) == 1.0
        assert 0.4 < straight_share(family, None, v3_roadway) < 0.6
    assert 0.4 < straight_share("intersection", None, RoadwayConfig(), 120) < 0.6
    with pytest.raises(ValueError, match="side_branch_straight"):
        RoadwayConfig(side_branch_straight=1.5)


def test_roughness_has_the_requested_sigma() -> None:
    sc = generate("straight", np.random.default_rng(3), {"roughness": 0.2, "straight_length": (80.0, 80.0)})
    nominal = sc.wall_segments(rough=False)
    rough = sc.wall_segments()
    mids = 0.5 * (rough[:, :2] + rough[:, 2:])
    off = point_segment_distance(mids, nominal)
    assert 0.1 < np.sqrt(np.mean(off**2)) < 0.3


def test_files_that_are_not_text_or_not_there_say_so(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="is a directory, not a scenario file"):
        load_scenario(tmp_path)
    with pytest.raises(ScenarioError, match=r"nowhere\.yaml: no such scenario file"):
        load_scenario(tmp_path / "nowhere.yaml")
    binary = tmp_path / "plan.yaml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    with pytest.raises(ScenarioError, match=r"plan\.yaml: a binary file"):
        load_scenario(binary)
    latin = tmp_path / "latin.yaml"
    latin.write_bytes("name: galería\n".encode("latin-1"))
    with pytest.raises(ScenarioError, match=r"latin\.yaml: not UTF-8 text \(byte 0xed at offset 11\)"):
        load_scenario(latin)


def test_numbers_in_exponent_form_are_numbers(tmp_path: Path) -> None:
    p = tmp_path / "exp.yaml"
    p.write_text("walls:\n  - [[-8, 2.5e0], [6e1, 2.5]]\n  - [[-8, -2.5], [60, -25e-1]]\nroute: [[2, 0], [5.8e1, 0]]\n")
    s = load_scenario(p)
    assert s.walls[0][1, 0] == 60.0 and s.walls[1][1, 1] == -2.5 and s.route[1, 0] == 58.0
    p.write_text("walls:\n  - [[-8, 2.5], [60, .inf]]\n  - [[-8, -2.5], [60, -2.5]]\nroute: [[2, 0], [58, 0]]\n")
    with pytest.raises(ScenarioError, match=r"walls\[0\]\[1\].*must be finite"):
        load_scenario(p)


json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**30), 10**30)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=8), inner, max_size=6),
    max_leaves=40,
)
near_miss = st.fixed_dictionaries(
    {"walls": json_values, "route": json_values},
    optional={"start": json_values, "junctions": json_values, "roughness": json_values, "width": json_values},
)


@given(doc=st.one_of(json_values, near_miss), as_json=st.booleans())
@settings(max_examples=150, deadline=2000)
def test_any_document_gives_a_scenario_or_a_scenario_error_naming_the_file(
    doc, as_json: bool, tmp_path_factory
) -> None:
    path = tmp_path_factory.mktemp("fuzz") / ("doc.json" if as_json else "doc.yaml")
    path.write_text(json.dumps(doc) if as_json else yaml.safe_dump(doc))
    try:
        load_scenario(path)
    except ScenarioError as exc:
        assert str(path) in str(exc)


def test_a_route_vertex_written_twice_is_dropped_and_the_loader_drives_it(tmp_path: Path) -> None:
    """As CAD exports write polylines: [8, 0], [30, 0], [30, 0], [52, 0]. The env reset on it once
    divided by zero projecting on the route."""
    import gymnasium as gym

    from agents import PIDFollower

    twice = {**GOOD, "route": [[2, 0], [30, 0], [30, 0], [30, 0], [58, 0]], "start": {"x": 2, "y": 0, "heading_deg": 0}}
    sc = load_scenario(_write(tmp_path, twice))
    np.testing.assert_array_equal(sc.route, [[2, 0], [30, 0], [58, 0]])
    env = gym.make(ENV_ID, scenario=sc, observation="both")
    pid = PIDFollower.for_env(env)
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        obs, _, term, _, info = env.step(pid.act(obs))
        assert np.isfinite(obs["edges"]).all() and not term
    assert info["progress"] > 5.0


def test_a_loader_that_cannot_fit_anywhere_along_its_heading_is_told_so(tmp_path: Path) -> None:
    """Across a 5 m drift the 10.5 m loader meets both walls; moving it along its heading would take
    it off the route, so the advice is not a move."""
    across = {**GOOD, "start": {"x": 20, "y": 0, "heading_deg": 90}}
    with pytest.raises(ScenarioError, match=r"'start' puts the loader .* cannot fit there") as err:
        load_scenario(_write(tmp_path, {**across, "start": {**across["start"], "heading_deg": 80}}))
    assert "move it" not in str(err.value)


def test_the_whole_loader_must_fit_at_the_start_and_at_the_goal(tmp_path: Path, drift_fields) -> None:
    """A start 2 m from a closed end wall: the rear body (5.9 m behind the joint) is in the wall;
    the error names the file, start, the wall and the move that clears it (4 m: 5.9 + 0.1 - 2)."""
    closed = drift_fields(length=50, behind=2)
    p = tmp_path / "tight.yaml"
    p.write_text(yaml.safe_dump(closed))
    with pytest.raises(ScenarioError) as err:
        load_scenario(p)
    message = str(err.value)
    assert "tight.yaml: field 'start' puts the loader" in message
    assert "the wall from (-2, -2.5) to (-2, 2.5)" in message and "move it 4 m forward" in message
    closed["route"] = [[5, 0], [57, 0]]  # clear at the start; at the goal the front (4.6 m) is 1.6 m into the wall
    p.write_text(yaml.safe_dump(closed))
    with pytest.raises(ScenarioError, match=r"'route' ends where the loader cannot stop.*move it 1\.75 m back"):
        load_scenario(p)
    closed["route"] = [[5, 0], [55, 0]]
    p.write_text(yaml.safe_dump(closed))
    assert load_scenario(p).route[-1, 0] == 55
    from mine_nav_env import VehicleConfig

    with pytest.raises(ScenarioError, match="start"):  # a longer loader does not fit where this one does
        load_scenario(p, VehicleConfig(rear_overhang=7.0))


def test_a_plan_with_huge_coordinates_loads_without_a_huge_grid(tmp_path: Path) -> None:
    far = {
        "walls": [[[-8, 2.5], [60, 2.5]], [[-8, -2.5], [60, -2.5]], [[1e9, 1e9], [1e9 + 1, 1e9]]],
        "route": [[0, 0], [50, 0]],
    }
    p = tmp_path / "far.yaml"
    p.write_text(yaml.safe_dump(far))
    assert len(load_scenario(p).walls) == 3
