"""Openings in a scan (detector.find_openings) on analytic junctions with known answers, and the
generator's ground truth of branch mouths."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from detector import OpeningsConfig, Side, detect, find_openings
from detector import openings as O
from detector.synthetic import segments_scan
from mine_nav_env.config import V2_OPENINGS, V3_OPENINGS


def _drift_with_branches(branches: list[tuple[float, float]], w: float = 5.0, bw: float = 5.0, length: float = 40.0):
    """A 5 m drift along +x from x = -8 (walls y = +-w/2, both ends closed) with 15 m branches whose
    axes cross the centre line at x = xc at angle a (deg, left +). Returns the segments and, per
    branch, the true mouth: centre on the drift's wall line, width along it, axis."""
    segs = [[-8, -w / 2, -8, w / 2], [length, -w / 2, length, w / 2]]
    walls = {1: [(-8.0, length)], -1: [(-8.0, length)]}
    truth = []
    for a_deg, xc in branches:
        a = math.radians(a_deg)
        side = 1 if a > 0 else -1
        u = np.array([math.cos(a), math.sin(a)])
        x_mid = xc + side * (w / 2) / math.tan(a)
        half = bw / (2 * abs(math.sin(a)))
        p, q = np.array([x_mid - half, side * w / 2]), np.array([x_mid + half, side * w / 2])
        segs += [[*p, *(p + 15 * u)], [*q, *(q + 15 * u)], [*(p + 15 * u), *(q + 15 * u)]]
        walls[side] = [piece for lo, hi in walls[side] for piece in ((lo, p[0]), (q[0], hi)) if piece[1] > piece[0]]
        truth.append({"centre": np.array([x_mid, side * w / 2]), "width": 2 * half, "axis": a})
    for side, pieces in walls.items():
        segs += [[lo, side * w / 2, hi, side * w / 2] for lo, hi in pieces]
    return np.array(segs, dtype=float), truth


def _match(openings, truth):
    best = min(openings, key=lambda o: math.dist(o.centre, truth["centre"]))
    assert math.dist(best.centre, truth["centre"]) < 1.0, f"no opening at the true mouth {truth['centre']}"
    return best


JUNCTIONS = {
    "T (90 deg left)": [(90.0, 6.0)],
    "cross": [(90.0, 6.0), (-90.0, 6.0)],
    "45 deg Y": [(45.0, 4.0)],
    "135 deg Y": [(135.0, 10.0)],
}


@pytest.mark.parametrize("name", list(JUNCTIONS))
def test_analytic_junctions_give_their_mouths_and_axes(name: str) -> None:
    segs, truths = _drift_with_branches(JUNCTIONS[name])
    ranges, angles = segments_scan(segs, sigma=0.012, rng=np.random.default_rng(0))
    openings = find_openings(detect(ranges, angles, rng=1))
    for truth in truths:
        o = _match(openings, truth)
        true_bearing = math.atan2(truth["centre"][1], truth["centre"][0])
        assert abs(o.bearing - true_bearing) < math.radians(3.0)
        assert o.width == pytest.approx(truth["width"], rel=0.12)
        assert o.axis_from_walls and abs(o.axis - truth["axis"]) < math.radians(5.0)
        assert o.axis_sigma < math.radians(5.0)
        assert o.side is (Side.LEFT if truth["axis"] > 0 else Side.RIGHT)
        # the branch is as wide as OpeningsConfig.branch_width: its centre line from its far wall
        assert math.dist(o.axis_crossing, truth["centre"]) < 0.5


def test_a_ts_wall_across_the_heading_gives_both_branches_their_axis() -> None:
    """A 5 m drift along +x ends in a T of 5 m branches whose near corners are slashed 4 m (as
    ``scenarios/t_junction_right.yaml``): the wall across the heading (x = 12.5) is the far wall
    of both branches, under half of its returns beyond each mouth. It gives each branch its axis
    and centre line (``axis_min_share`` 0.3); with v2's 0.6 neither mouth has a branch wall."""
    segs = np.array(
        [
            [-8, -2.5, -8, 2.5], [-8, 2.5, 3.5, 2.5], [-8, -2.5, 3.5, -2.5],  # the drift
            [3.5, 2.5, 7.5, 6.5], [3.5, -2.5, 7.5, -6.5],  # the slashes
            [7.5, 6.5, 7.5, 20], [7.5, -6.5, 7.5, -20], [12.5, -20, 12.5, 20],  # the T
            [7.5, 20, 12.5, 20], [7.5, -20, 12.5, -20],
        ],
        dtype=float,
    )  # fmt: skip
    ranges, angles = segments_scan(segs, sigma=0.012, rng=np.random.default_rng(0))
    result = detect(ranges, angles, rng=1)
    for config, walls in ((OpeningsConfig(), True), (OpeningsConfig(**V2_OPENINGS), False)):
        openings = find_openings(result, config)
        for side, y in ((Side.LEFT, 2.5), (Side.RIGHT, -2.5)):
            o = _match(openings, {"centre": np.array([8.0, y])})  # the mouth runs from x = 3.5 to 12.5
            assert o.side is side and o.width == pytest.approx(9.0, rel=0.05)
            assert o.axis_from_walls is walls, (config, o)
            if walls:
                assert abs(o.axis - math.copysign(math.pi / 2, y)) < math.radians(3.0)
                assert math.dist(o.axis_crossing, (10.0, y)) < 0.5  # the branch's centre line, x = 10


def test_the_drift_going_on_beyond_a_crossing_is_an_opening_ahead() -> None:
    segs, _ = _drift_with_branches(JUNCTIONS["cross"])
    ranges, angles = segments_scan(segs, sigma=0.012, rng=np.random.default_rng(0))
    ahead = [o for o in find_openings(detect(ranges, angles, rng=1)) if o.side is Side.AHEAD]
    assert ahead and abs(ahead[0].bearing) < math.radians(3.0) and ahead[0].width == pytest.approx(5.0, rel=0.1)
    assert abs(ahead[0].axis) < math.radians(3.0)


@pytest.mark.parametrize("sigma", [0.0, 0.012, 0.03])
def test_no_opening_in_a_closed_drift(sigma: float) -> None:
    segs = np.array([[-8, 2.5, 18, 2.5], [-8, -2.5, 18, -2.5], [18, -2.5, 18, 2.5], [-8, -2.5, -8, 2.5]], float)
    for seed in range(5):
        ranges, angles = segments_scan(segs, sigma=sigma, rng=np.random.default_rng(seed))
        assert find_openings(detect(ranges, angles, rng=seed)) == ()


def test_a_stopes_exit_is_found_in_its_far_wall() -> None:
    # a 16 m wide chamber from x = 2 to x = 14, entered along x; the exit drift (5 m) leaves its far wall
    segs = np.array(
        [
            [-8, 2.5, 2, 2.5], [-8, -2.5, 2, -2.5], [-8, -2.5, -8, 2.5],  # the access drift
            [2, 2.5, 2, 8], [2, -2.5, 2, -8], [2, 8, 14, 8], [2, -8, 14, -8],  # the chamber
            [14, 8, 14, 2.5], [14, -8, 14, -2.5],  # its far wall, cut by the exit
            [14, 2.5, 30, 2.5], [14, -2.5, 30, -2.5], [30, -2.5, 30, 2.5],  # the exit drift
        ],
        float,
    )  # fmt: skip
    ranges, angles = segments_scan(segs, sigma=0.012, rng=np.random.default_rng(0))
    openings = find_openings(detect(ranges, angles, rng=1))
    exit_ = _match(openings, {"centre": np.array([14.0, 0.0])})
    assert exit_.side is Side.AHEAD and exit_.width == pytest.approx(5.0, rel=0.1)
    assert abs(exit_.bearing) < math.radians(3.0) and abs(exit_.axis) < math.radians(5.0)


def test_a_shallow_hollow_in_a_wall_is_no_opening() -> None:
    # a 5 m long hollow 0.8 m deep in the left wall: a gap in the wall's line, but the loader's
    # nose would be in rock; v2's settings (no depth test) report it
    segs = np.array(
        [
            [-8, -2.5, 30, -2.5], [-8, -2.5, -8, 2.5], [30, -2.5, 30, 2.5], [-8, 2.5, 8, 2.5],
            [8, 2.5, 8, 3.3], [8, 3.3, 13, 3.3], [13, 3.3, 13, 2.5], [13, 2.5, 30, 2.5],
        ],
        float,
    )  # fmt: skip
    for seed in range(3):
        ranges, angles = segments_scan(segs, sigma=0.012, rng=np.random.default_rng(seed))
        result = detect(ranges, angles, rng=1)
        assert find_openings(result) == ()
        (hollow,) = find_openings(result, V2_OPENINGS)
        assert hollow.centre[0] == pytest.approx(10.5, abs=0.5) and hollow.depth == pytest.approx(0.8, abs=0.1)


def test_a_mouth_begins_where_the_wall_ends_not_where_its_inliers_do() -> None:
    # the right wall bends 0.25 m towards the drift over its last 3 m, to a corner at x = 4, where
    # a 5 m branch leaves: the wall's RANSAC line misses the bend (v2's settings start the mouth
    # before it); the line through the wall's last 3 m of returns follows it to the corner
    segs = np.array(
        [
            [-8, 2.5, 30, 2.5], [-8, -2.5, -8, 2.5], [30, -2.5, 30, 2.5], [-8, -2.5, 1, -2.5],
            [1, -2.5, 4, -2.25], [4, -2.25, 4, -17], [9, -2.5, 9, -17], [4, -17, 9, -17], [9, -2.5, 30, -2.5],
        ],
        float,
    )  # fmt: skip
    for seed in range(3):
        ranges, angles = segments_scan(segs, sigma=0.012, rng=np.random.default_rng(seed))
        result = detect(ranges, angles, rng=1)
        starts = {
            name: [o.start[0] for o in find_openings(result, cfg) if o.side is Side.RIGHT and o.end[0] > o.start[0]]
            for name, cfg in (("new", None), ("v2", V2_OPENINGS))
        }
        assert len(starts["new"]) == 1 and starts["new"][0] == pytest.approx(4.0, abs=0.4)
        assert all(x < 3.5 for x in starts["v2"])


def test_a_mouth_seen_at_a_grazing_angle_ends_where_the_wall_goes_on() -> None:
    # a 5 m branch leaves the left wall between x = 10.5 and 15.5, 13 m ahead; beyond it the wall
    # stands 0.3 m back. Seen along the drift, that wall's returns lie metres beyond the near
    # wall's extension in range: without resume_margin the mouth runs on along it (its centre past
    # max_range, so no opening at all)
    segs = np.array(
        [
            [-8, -2.5, 40, -2.5], [-8, 2.5, 10.5, 2.5], [10.5, 2.5, 10.5, 17.5], [15.5, 2.8, 15.5, 17.5],
            [10.5, 17.5, 15.5, 17.5], [15.5, 2.8, 40, 2.8], [-8, -2.5, -8, 2.5], [40, -2.5, 40, 2.8],
        ],
        float,
    )  # fmt: skip
    for seed in range(3):
        ranges, angles = segments_scan(segs, sigma=0.012, rng=np.random.default_rng(seed))
        result = detect(ranges, angles, rng=1)
        (mouth,) = [o for o in find_openings(result) if o.side is Side.LEFT]
        assert mouth.start[0] == pytest.approx(10.5, abs=0.3) and mouth.end[0] == pytest.approx(15.5, abs=0.3)
        assert mouth.bounded
        assert not [o for o in find_openings(result, {"resume_margin": 0.0}) if o.side is Side.LEFT]


def test_the_records_are_the_openings_merged_and_nearest_first() -> None:
    segs, _ = _drift_with_branches(JUNCTIONS["cross"])
    ranges, angles = segments_scan(segs, sigma=0.012, rng=np.random.default_rng(0))
    result = detect(ranges, angles, rng=1)
    openings, records = find_openings(result), O.opening_records(result)
    # each mouth is found from the walls on both its sides (and the drift's end from both walls)
    assert [o.side for o in openings] == [Side.RIGHT, Side.LEFT, Side.AHEAD]
    assert records.shape == (3, O.OPENING_FIELDS) and np.all(np.diff(records[:, O.O_RANGE]) >= 0)
    for o, r in zip(openings, records, strict=True):
        assert (o.bearing, o.range, o.width, o.axis, o.depth) == (
            r[O.O_BEARING],
            r[O.O_RANGE],
            r[O.O_WIDTH],
            r[O.O_AXIS],
            r[O.O_DEPTH],
        )
        assert o.start == (r[O.O_AX], r[O.O_AY]) and o.end == (r[O.O_BX], r[O.O_BY]) and o.support == r[O.O_SUPPORT]
        np.testing.assert_array_equal(O.opening_record(o), r)  # the record, rebuilt from the object
    for i, a in enumerate(openings):
        assert all(math.dist(a.centre, b.centre) > OpeningsConfig().merge_distance for b in openings[i + 1 :])
    cfg = OpeningsConfig(merge_distance=0.7)
    assert cfg.as_array[O.P_MERGE] == 0.7 and cfg.as_array is cfg.as_array


def test_openings_config_validates() -> None:
    with pytest.raises(ValueError, match=r"min_width must be a finite number > 0"):
        OpeningsConfig(min_width=0.0)
    with pytest.raises(ValueError, match=r"ahead_angle_deg must lie in \[1.0, 89.0\]"):
        OpeningsConfig(ahead_angle_deg=95.0)
    with pytest.raises(ValueError, match=r"min_depth must be a finite number >= 0"):
        OpeningsConfig(min_depth=-1.0)
    with pytest.raises(ValueError, match=r"end_fit_length must be a finite number >= 0"):
        OpeningsConfig(end_fit_length=math.nan)
    with pytest.raises(ValueError, match=r"grazing_slope must be a finite number >= 0"):
        OpeningsConfig(grazing_slope=-2.0)
    with pytest.raises(ValueError, match=r"axis_min_share must lie in \[0.05, 1.0\]"):
        OpeningsConfig(axis_min_share=0.0)
    with pytest.raises(ValueError, match=r"resume_margin must lie in \[0.0, 0.5\]"):
        OpeningsConfig(through_margin=0.5, resume_margin=0.6)
    with pytest.raises(ValueError, match="unknown option"):
        find_openings(detect(np.full(11, 3.0), np.linspace(-1, 1, 11)), {"width": 3})


special = st.sampled_from([np.nan, np.inf, -np.inf, 0.0, 20.0, 1e9, -1.0])
scans = arrays(np.float64, 541, elements=st.one_of(st.floats(0.0, 25.0), special))


@given(ranges=scans, seed=st.integers(0, 2**31))
@settings(max_examples=60, deadline=None)
def test_arbitrary_scans_give_finite_openings_and_never_raise(ranges: np.ndarray, seed: int) -> None:
    angles = np.deg2rad(-135.0 + 0.5 * np.arange(541))
    for o in find_openings(detect(ranges, angles, rng=seed)):
        values = [o.bearing, o.range, o.width, o.axis, o.axis_sigma, *o.start, *o.end]
        assert all(math.isfinite(v) for v in values) and o.width >= OpeningsConfig().min_width
        assert o.support >= 2


@pytest.mark.parametrize(
    "ranges",
    [np.full(541, np.nan), np.full(541, np.inf), np.zeros(541), np.full(541, 20.0), np.r_[5.0, np.full(540, 20.0)]],
)
def test_no_evidence_no_opening(ranges: np.ndarray) -> None:
    angles = np.deg2rad(-135.0 + 0.5 * np.arange(541))
    assert find_openings(detect(ranges, angles)) == ()


def test_generated_junctions_know_their_mouths_and_the_env_reports_them(v3_roadway) -> None:
    import gymnasium as gym

    from mine_nav_env import ENV_ID, generate

    scenario = generate("irregular_intersection", np.random.default_rng(3), v3_roadway)
    junction = scenario.junctions[0]
    mouths = scenario.mouths()
    assert len(mouths) == len(junction.branches) >= 1
    for branch, mouth in zip(junction.branches, mouths, strict=True):
        assert mouth.axis == pytest.approx(junction.heading + branch.angle)
        assert mouth.branch_width == branch.width and mouth.taken == branch.taken
        assert mouth.width >= branch.width / abs(math.sin(branch.angle)) - 0.3, "the walls' gap holds the branch"
    env = gym.make(ENV_ID, scenario=scenario, task={"start_lateral_noise": 0.0, "start_heading_noise_deg": 0.0})
    _, info = env.reset(seed=0)
    x, y, th = env.unwrapped._world.sensor_pose()
    rows = info["true_openings"]
    assert rows.shape == (8, 7)
    seen = rows[rows[:, 0] == 1.0][:, 1:]
    assert len(seen) >= 1 and not rows[len(seen) :].any() and np.all(np.diff(seen[:, 1]) >= 0)
    for row in seen:
        mouth = min(mouths, key=lambda m: abs(m.width - row[3]) + abs(m.branch_width - row[4]))
        dx, dy = mouth.centre[0] - x, mouth.centre[1] - y
        assert row[1] == pytest.approx(math.hypot(dx, dy))
        assert row[0] == pytest.approx(math.atan2(dy, dx) - th, abs=1e-9)
        assert row[5] == float(mouth.taken)


def test_the_judge_reports_each_family_with_the_settings_asked_for(tmp_path) -> None:
    import json

    from mine_nav_tools.openings import main as judge

    out = judge(["--poses", "4", "--json", str(tmp_path / "j.json"), "--workers", "2"])
    assert json.loads((tmp_path / "j.json").read_text()) == json.loads(json.dumps(out, default=float))
    # the families spread over processes: the same figures as in one
    judge(["--poses", "4", "--json", str(tmp_path / "one.json"), "--workers", "1"])
    assert (tmp_path / "one.json").read_text() == (tmp_path / "j.json").read_text()
    assert set(out["junctions"]) == {"intersection", "multi_intersection", "irregular_intersection"}
    for r in out["junctions"].values():
        assert r["poses"] == 4 and r["branches_judged"] > 0 and 0.0 <= r["detected_rate"] <= 1.0
    assert out["config"]["min_depth"] == OpeningsConfig().min_depth
    v2 = judge(["--poses", "2", "--env-version", "2", "--openings-min-width", "4"])["config"]
    assert {k: v2[k] for k in V2_OPENINGS} == V2_OPENINGS and v2["min_width"] == 4.0
    v3 = judge(["--poses", "2", "--env-version", "3"])["config"]
    assert {k: v3[k] for k in V3_OPENINGS} == V3_OPENINGS and v3["axis_min_share"] != V2_OPENINGS["axis_min_share"]


def test_the_tracked_judge_finds_at_least_what_each_scan_alone_does(tmp_path) -> None:
    from mine_nav_tools.openings import main as judge

    out = judge(["--poses", "6", "--history", "3", "--tracking-confirm", "2", "--plots", str(tmp_path)])
    assert (tmp_path / "openings_intersection.png").stat().st_size > 10_000
    assert out["history_m"] == 3.0 and out["tracking"]["confirm"] == 2
    for r in out["junctions"].values():
        assert r["branches_judged"] > 0 and r["detected_rate"] >= r["detected_this_scan_rate"]
    assert "detected_this_scan_rate" not in judge(["--poses", "1"])["junctions"]["intersection"]
    for bad in (["--history", "-1"], ["--history", "nan"], ["--tracking-confirm", "0"]):
        with pytest.raises(SystemExit):
            judge(["--poses", "1", *bad])


def test_the_judge_matches_a_mouth_only_with_openings_along_its_line() -> None:
    from detector import Opening
    from mine_nav_tools.openings import line_angle

    def gap(start, end):
        return Opening(0.0, 5.0, 6.0, Side.LEFT, 1.5, 0.1, False, start, end, True, 10, (5.0, 2.5), 2.0)

    along, across = gap((2.0, 2.5), (8.0, 2.5)), gap((10.0, 3.0), (10.0, -3.0))
    assert line_angle(along, 0.0) == pytest.approx(0.0) and line_angle(along, math.pi) == pytest.approx(0.0, abs=1e-12)
    assert line_angle(across, 0.0) == pytest.approx(math.pi / 2) and line_angle(across, -math.pi / 2) < 1e-12
    assert line_angle(along, math.radians(30.0)) == pytest.approx(math.radians(30.0))


def test_the_judge_counts_an_opening_across_the_branch_entrance() -> None:
    from detector import Opening
    from mine_nav_tools.openings import across_entrance

    def gap(start, end):
        return Opening(0.0, 5.0, 6.0, Side.LEFT, 1.5, 0.1, False, start, end, True, 10, (5.0, 2.5), 2.0)

    # a branch leaving to the left, square, its axis meeting the drift's wall line at (8, 2.5)
    on_wall, axis = np.array([8.0, 2.5]), math.pi / 2
    assert across_entrance(gap((5.5, 5.5), (10.5, 5.5)), on_wall, axis)  # across it, 3 m in
    assert across_entrance(gap((5.5, 2.0), (10.5, 2.0)), on_wall, axis)  # 0.5 m short of the wall line
    assert not across_entrance(gap((5.5, 11.0), (10.5, 11.0)), on_wall, axis)  # beyond the branch's first 8 m
    assert not across_entrance(gap((7.0, 3.0), (9.0, 9.0)), on_wall, axis)  # along the branch, not across
    assert not across_entrance(gap((10.0, 5.5), (14.0, 5.5)), on_wall, axis)  # beside the axis
    # a 45 deg branch: an opening square to its axis counts, one along it does not
    oblique = math.pi / 4
    assert across_entrance(gap((9.0, 5.0), (11.0, 3.0)), on_wall, oblique)
    assert not across_entrance(gap((9.0, 6.0), (11.0, 8.0)), on_wall, oblique)
