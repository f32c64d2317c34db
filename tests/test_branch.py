"""The commanded branch in the ``edges`` observation (since MineNav-v2) and the PID that plans along it."""

import copy
import dataclasses
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import mine_nav_env
from agents import OracleFollower, PIDFollower, PIDGains
from agents.evaluate import make_controller, run_episode
from agents.pid import EDGES_ONLY, rounded_corner
from detector import EdgeTracker, Opening, Side, detect, find_openings
from mine_nav_env import BRANCH_LAYOUT, EDGE_BRANCH_LAYOUT, EDGE_LAYOUT
from mine_nav_env.observation import (
    BRANCH_PART,
    branch_axis,
    branch_features,
    branch_kernel,
    commanded_opening,
    edge_tracker,
)

B = EDGE_BRANCH_LAYOUT
V3 = "MineNav-v3"  # the tests of the PID at generated junctions were written on v3's roadways


def _drive(env: gym.Env, seed: int, actions: list[np.ndarray] | None = None) -> tuple[list, list]:
    """Observations and actions of a drive: the given actions, or the PID's."""
    pid = PIDFollower.for_env(env)
    obs, _ = env.reset(seed=seed)
    pid.reset()
    seen, taken = [obs], []
    for k in range(len(actions) if actions is not None else 2000):
        action = pid.act(obs) if actions is None else actions[k]
        obs, _, term, trunc, _ = env.step(action)
        seen.append(obs)
        taken.append(action)
        if term or trunc:
            break
    return seen, taken


def test_v2_observation_is_v1s_with_the_branch_after_it() -> None:
    v2, actions = _drive(gym.make("MineNav-v2", scenario="intersection"), 5)
    v1, _ = _drive(gym.make("MineNav-v1", scenario="intersection"), 5, actions)
    assert len(v1) == len(v2) > 100 and any(o[B.branch_valid] for o in v2)
    np.testing.assert_array_equal(np.array(v1), np.array(v2)[:, : EDGE_LAYOUT.size])
    space = gym.make("MineNav-v2").observation_space
    assert space.shape == (EDGE_LAYOUT.size + BRANCH_LAYOUT.size,) and all(space.contains(o) for o in v2)


def test_the_commanded_branch_is_seen_at_a_left_turn_and_never_in_a_straight_drift() -> None:
    env = gym.make(V3, scenario="intersection")
    pid = PIDFollower.for_env(env)
    seen = []
    for seed in range(3000, 3040):  # left turns at a 90 deg branch
        obs, info = env.reset(seed=seed)
        if env.unwrapped.scenario.junctions[0].command != mine_nav_env.Command.LEFT:
            continue
        pid.reset()
        for _ in range(60):  # the approach: the mouth is 12-20 m ahead
            obs, *_, info = env.step(pid.act(obs))
        if obs[B.branch_valid] > 0.5:
            truth = next(r for r in info["true_openings"] if r[0] > 0 and r[6] > 0)
            # the bearing of the mouth's centre: the true mouth is rounded off where the turn is mined out
            seen.append((obs[B.branch_axis] * math.pi - truth[3], obs[B.branch_bearing] * math.pi - truth[1]))
    assert len(seen) >= 8
    axis_error, bearing_error = np.abs(np.array(seen)).T
    assert np.median(axis_error) < math.radians(3.0) and np.median(bearing_error) < math.radians(10.0)
    straight = gym.make(V3, scenario="straight")
    for seed in range(3):
        assert all(o[B.branch_valid] == 0.0 for o in _drive(straight, seed)[0])


def _opening(start: tuple[float, float], end: tuple[float, float], axis: float, walls: bool, crossing=None) -> Opening:
    centre = (0.5 * (start[0] + end[0]), 0.5 * (start[1] + end[1]))
    return Opening(
        math.atan2(centre[1], centre[0]), math.hypot(*centre), math.dist(start, end), Side.LEFT,
        axis, 0.1, walls, start, end, True, 20, crossing or centre, 5.0,
    )  # fmt: skip


def test_branch_features_known_answers() -> None:
    out = np.full(BRANCH_LAYOUT.size, 7.0, dtype=np.float32)
    branch_features(None, 0.0, 20.0, out)
    assert np.all(out == 0.0)
    # a mouth 4 m to the left, from x = 6 to x = 11; the free-space axis stands in as the mouth's normal
    free = _opening((6.0, 4.0), (11.0, 4.0), 1.2, walls=False)
    assert branch_axis(free) == pytest.approx((math.pi / 2, False))
    branch_features(free, 0.1, 20.0, out)  # the sensor looks 0.1 rad left of its scan frame's x axis
    expected = [1.0, (math.atan2(4.0, 8.5) - 0.1) / math.pi, math.hypot(8.5, 4.0) / 20, (math.pi / 2 - 0.1) / math.pi]
    np.testing.assert_allclose(out, [*expected, 5.0 / 20, 0.0, expected[1], expected[2]], rtol=1e-6)
    walls = _opening((6.0, 4.0), (11.0, 4.0), 0.7, walls=True, crossing=(10.0, 4.0))
    assert branch_axis(walls) == (0.7, True)
    branch_features(walls, 0.0, 20.0, out)
    np.testing.assert_allclose(
        out[[3, 5, 6, 7]], [0.7 / math.pi, 1.0, math.atan2(4, 10) / math.pi, math.hypot(4, 10) / 20]
    )
    assert commanded_opening((free,), 0) is free and commanded_opening((free,), 2) is None
    assert commanded_opening((free,), 1) is None


special = st.sampled_from([np.nan, np.inf, -np.inf, 0.0, 20.0, 1e9, -1.0])
scans = arrays(np.float64, 541, elements=st.one_of(st.floats(0.0, 25.0), special))


@given(ranges=scans, seed=st.integers(0, 2**31), command=st.integers(0, 2))
@settings(max_examples=60, deadline=None)
def test_arbitrary_scans_give_branch_features_inside_the_space(ranges: np.ndarray, seed: int, command: int) -> None:
    angles = np.deg2rad(-135.0 + 0.5 * np.arange(541))
    out = np.empty(BRANCH_LAYOUT.size, dtype=np.float32)
    branch_features(commanded_opening(find_openings(detect(ranges, angles, rng=seed)), command), 0.0, 20.0, out)
    low = np.array([f.low for f in BRANCH_LAYOUT.fields], dtype=np.float32)
    high = np.array([f.high for f in BRANCH_LAYOUT.fields], dtype=np.float32)
    assert np.all(np.isfinite(out)) and np.all(out >= low) and np.all(out <= high)
    assert out[0] in (0.0, 1.0) and (out[0] == 1.0 or np.all(out == 0.0))


def _both_paths(tracker: EdgeTracker, ranges: np.ndarray, seed: int, command: int) -> tuple[np.ndarray, ...]:
    """The branch features by the env's one compiled pass and by the objects, and the gates after."""
    by_objects = copy.deepcopy(tracker)
    records = tracker.openings(ranges, rng=seed)
    fused = np.empty(BRANCH_LAYOUT.size, dtype=np.float32)
    branch_kernel(records, command, tracker.heading, 20.0, fused)
    result = by_objects.detect(ranges, rng=seed)
    opening = commanded_opening(find_openings(result, tracker.openings_config), command)
    objects = np.empty(BRANCH_LAYOUT.size, dtype=np.float32)
    branch_features(opening, by_objects.heading, 20.0, objects)
    assert np.array_equal(tracker.last_features, by_objects.last_features)
    assert tracker.gate == by_objects.gate
    return fused, objects


@given(ranges=scans, seed=st.integers(0, 2**31), command=st.integers(0, 2), heading=st.floats(-0.5, 0.5))
@settings(max_examples=60, deadline=None)
def test_the_compiled_branch_is_the_objects_one_on_arbitrary_scans(ranges, seed, command, heading) -> None:
    tracker = EdgeTracker(np.deg2rad(-135.0 + 0.5 * np.arange(541)), heading=heading)
    fused, objects = _both_paths(tracker, ranges, seed, command)
    np.testing.assert_array_equal(fused, objects)


def test_the_compiled_branch_is_the_objects_one_through_junctions() -> None:
    env = gym.make("MineNav-v5", scenario="multi_intersection", observation="edges")
    tracker = edge_tracker(env.unwrapped.config)
    oracle = OracleFollower(env)
    obs, info = env.reset(seed=3)
    oracle.reset()
    seen = 0
    for k in range(600):
        obs, _, term, trunc, info = env.step(oracle.act_info(obs, info))
        fused, objects = _both_paths(tracker, env.unwrapped.last_scan, k, info["route_command"])
        np.testing.assert_array_equal(fused, objects)
        seen += fused[0] == 1.0
        if term or trunc:
            break
    assert seen > 50  # branches were in view


def test_pid_gains_validate() -> None:
    with pytest.raises(ValueError, match=r"exit_cone_deg must lie in \[1.0, 90.0\]"):
        PIDGains().replace(exit_cone_deg=0.0)
    with pytest.raises(ValueError, match=r"branch_weight must lie in \[0.0, 1.0\]"):
        PIDGains().replace(branch_weight=1.5)
    with pytest.raises(ValueError, match="turn_shift"):
        PIDGains().replace(turn_shift=-1.0)
    with pytest.raises(ValueError, match=r"square_cone_deg must lie in \[0.0, 90.0\]"):
        PIDGains().replace(square_cone_deg=120.0)
    with pytest.raises(ValueError, match="turn_radius"):
        PIDGains().replace(turn_radius=-2.0)
    with pytest.raises(ValueError, match="handover_past"):
        PIDGains().replace(handover_past=-1.0)
    with pytest.raises(ValueError, match="wall_mouth_ratio"):
        PIDGains().replace(wall_mouth_ratio=-1.0)
    with pytest.raises(
        ValueError, match=r"odometry: 'midpoint' is not valid; valid options: \['step_mean', 'step_end'\]"
    ):
        PIDGains().replace(odometry="midpoint")


@pytest.mark.parametrize(("turn_deg", "radius"), [(-90.0, 5.0), (60.0, 8.0), (150.0, 8.0)])
def test_a_rounded_corner_is_an_arc_tangent_to_both_legs(turn_deg: float, radius: float) -> None:
    corner, d = np.array([10.0, 0.0]), np.array([1.0, 0.0])
    a = np.array([math.cos(math.radians(turn_deg)), math.sin(math.radians(turn_deg))])
    pts = np.array(rounded_corner(corner, d, a, radius))
    half = math.radians(abs(turn_deg)) / 2
    r = min(radius, radius / math.tan(half))  # tangents at most radius long
    t = r * math.tan(half)
    np.testing.assert_allclose(pts[0], corner - t * d, atol=1e-9)
    np.testing.assert_allclose(pts[-1], corner + t * a, atol=1e-9)
    centre = pts[0] + math.copysign(r, turn_deg) * np.array([-d[1], d[0]])
    np.testing.assert_allclose(np.hypot(*(pts - centre).T), r, atol=1e-9)
    steps = np.degrees(np.abs(np.diff(np.unwrap(np.arctan2(*(pts - centre).T[::-1])))))
    assert np.all(steps <= 10.0 + 1e-9)
    assert rounded_corner(corner, d, a, 0.0) == [corner]


SCENARIOS = Path(__file__).parents[1] / "scenarios"
HAND_MADE = sorted(SCENARIOS.glob("*.yaml"))


@pytest.mark.slow
@pytest.mark.parametrize("path", HAND_MADE, ids=[p.stem for p in HAND_MADE])
def test_the_pid_drives_each_hand_made_scenario_to_its_goal(path: Path) -> None:
    """Seeds 0-2 of each validation file reach the goal."""
    env = gym.make(mine_nav_env.ENV_ID, scenario=str(path), observation="both")
    pid = make_controller("pid", env)
    assert all(run_episode(env, pid, seed)["success"] for seed in range(3))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["crosscut_slashed_right", "dog_leg"])
def test_the_square_branch_rule_turns_into_slashed_crosscuts(name: str) -> None:
    """Slashed corners open the drift's wall early, so the turn timed from that opening comes late
    and the loader meets the far corner (every episode with the rule off); with the corner on the
    square branch's measured centre line, rounded (the defaults), it reaches the goal."""
    path = Path(__file__).parents[1] / "scenarios" / f"{name}.yaml"
    env = gym.make(mine_nav_env.ENV_ID, scenario=str(path), observation="both")
    square = make_controller("pid", env)
    timed = make_controller("pid", env, PIDGains().replace(square_cone_deg=0.0, turn_radius=0.0))
    assert all(run_episode(env, square, seed)["success"] for seed in range(3))
    assert not any(run_episode(env, timed, seed)["success"] for seed in range(3))


def test_a_plan_hands_over_in_a_narrow_branch_whose_walls_begin_just_ahead() -> None:
    """Right turns into 4.0-4.1 m branches (irregular intersections, tuning seeds): where the
    widened exit narrows to the branch, the detector reads no run ahead of either wall (each is a
    region of its own, beginning just ahead of the sensor). Waiting for one, the plan pursued its
    dead-reckoned line into the wall; 8 m into the branch it hands over to the walls instead."""
    env = gym.make(V3, scenario="irregular_intersection", observation="both")
    seeds = (3056, 3080)
    default = make_controller("pid", env, EDGES_ONLY)  # the plan's rule, alone
    waiting = make_controller("pid", env, EDGES_ONLY.replace(handover_past=0.0))
    assert all(run_episode(env, default, seed)["success"] for seed in seeds)
    assert not any(run_episode(env, waiting, seed)["success"] for seed in seeds)


def test_a_turn_into_a_slashed_crosscut_keeps_its_square_plan_past_the_chamfer() -> None:
    """Generated slashed crosscuts (tuning seeds): the openings take the far slash's chamfer, 45 deg
    off the branch, for the branch's wall, and the plan turned along it into the corner. Beyond a
    mouth three drift widths wide (the slashes and the branch together) the walls' direction is
    not taken, and the square plan reaches the goal."""
    env = gym.make(V3, scenario="slashed_crosscut", observation="both")
    seeds = (3025, 3026, 3029)
    default = make_controller("pid", env, EDGES_ONLY)  # the plan's rule, alone
    taking_walls = make_controller("pid", env, EDGES_ONLY.replace(wall_mouth_ratio=0.0))
    assert all(run_episode(env, default, seed)["success"] for seed in seeds)
    assert not any(run_episode(env, taking_walls, seed)["success"] for seed in seeds)


def test_a_blind_turn_follows_the_wall_into_a_branch_whose_walls_come_into_view_too_late() -> None:
    """The 60 deg Y of a 4.8 m drift, its corners cut back 6 m: the branch's left wall faces away
    until the sensor is 37 m along the drift, too late to place the turn, so the plan turns 90 deg
    at its timed corner into the nose. Following the left wall's contour on the raw scan, the
    loader bends with the cut-back corner into the branch."""
    env = gym.make(mine_nav_env.ENV_ID, scenario=str(SCENARIOS / "y_left_60_narrow.yaml"), observation="both")
    contour = make_controller("pid", env, PIDGains().replace(shield_margin=0.0))  # the blind turn alone
    planned = make_controller("pid", env, PIDGains().replace(blind_turn="plan", shield_margin=0.0))
    assert all(run_episode(env, contour, seed)["success"] for seed in range(3))
    assert not any(run_episode(env, planned, seed)["success"] for seed in range(3))


def test_the_shield_keeps_a_follower_off_the_wall_it_steers_for() -> None:
    """Told to hold 0.8 m from the left wall with a body 1.35 m half-wide, the wall follower hits it
    in every episode; the shield, keeping the bodies' rollout 0.35 m from the returns, overrides it
    for a few."""
    env = gym.make(V3, scenario="straight", observation="both")
    seeds = range(3000, 3010)
    hugging = make_controller("pid-left", env, PIDGains().replace(clearance=0.8, shield_margin=0.0))
    shielded = make_controller("pid-left", env, PIDGains().replace(clearance=0.8))
    assert not any(run_episode(env, hugging, seed)["success"] for seed in seeds)
    assert sum(run_episode(env, shielded, seed)["success"] for seed in seeds) >= 3


def test_the_contour_turn_needs_the_raw_scan() -> None:
    edges = gym.make(V3, scenario="intersection")
    assert PIDFollower.for_env(edges).gains == EDGES_ONLY  # the edges alone: the dead-reckoned plan
    with pytest.raises(ValueError, match="observation='both' and scan_beams=None, got observation='edges'"):
        PIDFollower.for_env(edges, PIDGains())
    coarse = gym.make(mine_nav_env.ENV_ID, observation="both", scan_beams=60)
    with pytest.raises(ValueError, match="scan_beams=60"):
        PIDFollower.for_env(coarse, PIDGains())
    both = gym.make(V3, scenario="intersection", observation="both")
    pid = PIDFollower.for_env(both)
    assert pid.gains == PIDGains()
    obs, _ = both.reset(seed=0)
    with pytest.raises(ValueError, match="act\\(\\) takes the observation='both' mapping"):
        pid.act(obs["edges"])
    with pytest.raises(ValueError, match="give reads_scan=True"):
        PIDFollower(PIDGains())
    with pytest.raises(ValueError, match=r"BlindTurnGains\.mode"):
        PIDGains().replace(blind_turn="sideways")
    with pytest.raises(ValueError, match=r"BlindTurnGains\.clearance"):
        PIDGains().replace(contour_clearance=0.0)
    with pytest.raises(ValueError, match=r"ShieldGains\.margin"):
        PIDGains().replace(shield_margin=-0.1)
    assert not EDGES_ONLY.reads_scan and PIDGains().replace(blind_turn="plan").reads_scan  # the shield reads it too


def _plan_end_errors(odometry: str) -> np.ndarray:
    """Where the dead-reckoned front axle ends each junction turn, less where it is (plan frame), m."""
    env = gym.make(V3, scenario="intersection")
    pid = PIDFollower.for_env(env, EDGES_ONLY.replace(odometry=odometry))  # on the plan it dead-reckons
    l1 = env.unwrapped.config.vehicle.front_axle_to_joint

    def axle(info: dict) -> tuple[np.ndarray, float]:
        x, y, th = info["pose"]
        return np.array([x + l1 * math.cos(th), y + l1 * math.sin(th)]), th

    errors = []
    for seed in range(3000, 3012):
        obs, info = env.reset(seed=seed)
        pid.reset()
        start = last = None
        while True:
            before, planned = axle(info), pid.plan is not None
            obs, _, term, trunc, info = env.step(pid.act(obs))
            if pid.plan is not None and not planned:
                start, last = before, None  # the plan frame: the front axle where the plan was laid
            elif pid.plan is not None and start is not None and abs(pid.junction.pose[2]) > 1.2:
                (o, th0), (now, _) = start, axle(info)
                c, s = math.cos(th0), math.sin(th0)
                rel = now - o
                last = pid.junction.pose[:2] - np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]])
            elif pid.plan is None and start is not None:
                if last is not None:  # a turn, not a plan that ended before turning
                    errors.append(last)
                start = None
            if term or trunc:
                break
    return np.array(errors)


def test_dead_reckoning_with_the_steps_mean_readings_keeps_the_turn_on_its_path() -> None:
    """A plan slows the loader from 2.5 to 1.5 m/s as it begins: integrated with each step's
    end readings, the dead-reckoned pose falls short along the drift by about 0.3 m over a 90 deg
    turn; with the step's mean (the default), by half as much."""
    mean, end = _plan_end_errors("step_mean"), _plan_end_errors("step_end")
    assert len(mean) >= 5 and len(end) == len(mean)
    assert np.median(end[:, 0]) < -0.2
    assert np.median(np.abs(mean[:, 0])) < 0.6 * np.median(np.abs(end[:, 0]))


def _successes(env_id: str, family: str, seeds: range, gains: PIDGains | None = None, observation: str = "both") -> int:
    env = gym.make(env_id, scenario=family, observation=observation)
    pid = make_controller("pid", env, gains)
    return sum(run_episode(env, pid, seed)["success"] for seed in seeds)


@pytest.mark.slow
def test_the_pid_takes_oblique_branches_with_the_branch_in_view() -> None:
    """Seeds 3000-3019 (tuning seeds): on v1's observation the PID plans a 90 deg turn; with v2's
    commanded branch (and the newest version's) it turns along the branch."""
    seeds = range(3000, 3020)
    assert _successes("MineNav-v1", "irregular_intersection", seeds, observation="edges") <= 14
    assert _successes("MineNav-v2", "irregular_intersection", seeds) >= 18
    assert _successes(V3, "irregular_intersection", seeds) >= 18


@pytest.mark.slow
def test_the_pid_crosses_stopes_without_chasing_a_lone_chamber_wall() -> None:
    """Seeds 3000-3019: following the one chamber wall in view at half a drift width, the PID
    veers into the chamber's far wall; holding its heading there, it crosses, on v1 (blind to
    the exit) and on v2 (aiming at it)."""
    seeds = range(3000, 3020)
    assert _successes("MineNav-v1", "stope", seeds, EDGES_ONLY.replace(lone_wall_jump=0.0), "edges") <= 14
    assert _successes("MineNav-v1", "stope", seeds) >= 18
    assert _successes("MineNav-v2", "stope", seeds) >= 18


def test_the_branch_part_follows_the_v1_fields() -> None:
    assert BRANCH_PART == slice(EDGE_LAYOUT.size, B.size) and B.branch_valid == EDGE_LAYOUT.size


def _chamber_observation(left: float) -> np.ndarray:
    """Straight on, with only the left wall in view, ``left`` m off and parallel."""
    obs = np.zeros(B.size, dtype=np.float32)
    obs[B.left_valid], obs[B.left_distance], obs[B.left_free_ahead] = 1.0, left / 20.0, 0.5
    obs[B.speed] = 0.6
    obs[B.command] = (0.0, 1.0, 0.0)
    return obs


def test_a_lone_wall_far_beyond_the_drift_is_not_followed() -> None:
    """Entering a chamber, one wall stands 6.7 m off and the other is out of view: the follower
    holds its heading instead of closing to half a drift width of the wall it sees."""
    both = np.zeros(B.size, dtype=np.float32)
    both[[B.left_valid, B.right_valid]] = 1.0
    both[[B.left_distance, B.right_distance]] = 2.5 / 20.0
    both[B.command] = (0.0, 1.0, 0.0)
    for gains, steers_left in ((EDGES_ONLY, False), (EDGES_ONLY.replace(lone_wall_jump=0.0), True)):
        pid = PIDFollower(gains)
        pid.act(both)  # a 5 m drift: half-width 2.5 m
        action = pid.act(_chamber_observation(6.7))
        assert bool(action[0] > 0.5) == steers_left, action
    pid = PIDFollower()
    pid.act(both)
    assert pid.act(_chamber_observation(3.0))[0] > 0.1  # within the jump: followed as before


def test_gains_saved_before_a_field_existed_keep_its_value_of_then() -> None:
    """Models saved their gains flat, and some before a gain existed: those keep their value of then."""
    added = (
        *("lone_wall_jump", "handover_free", "handover_past", "odometry", "square_cone_deg", "turn_radius"),
        *("wall_mouth_ratio", "blind_turn", "shield_margin"),
    )
    saved = {k: v for k, v in PIDGains().flat().items() if k not in added}
    old = PIDGains.from_saved(saved).flat()
    assert [old[k] for k in added] == [0.0, 2.0, 0.0, "step_end", 0.0, 0.0, 0.0, "plan", 0.0]
    assert PIDGains.from_saved(PIDGains().replace(handover_free=3.0).flat()) == PIDGains().replace(handover_free=3.0)
    nested = dataclasses.asdict(PIDGains().replace(kp=0.3))
    assert PIDGains.from_saved(nested) == PIDGains().replace(kp=0.3)
    with pytest.raises(ValueError, match=r"unknown gain 'not_a_gain'; valid: the concerns \['loop'"):
        PIDGains.from_saved({"not_a_gain": 1.0})
