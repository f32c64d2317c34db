"""The left-right mirror (agents.symmetry): the observation's mirror image, the env's symmetry it
rests on, the latch, the wrapper and a mirrored policy's driver."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import mine_nav_env
from agents.envs import TrainingWrappers
from agents.imitation import DaggerConfig
from agents.oracle import OracleFollower
from agents.policy import LoadedPolicy
from agents.ppo import PPOConfig, train
from agents.residual import ResidualConfig
from agents.symmetry import CommandMirror, MirrorLatch, MirrorStraight, mirror_edges, mirror_scan
from mine_nav_env import EDGE_BRANCH_LAYOUT as L
from mine_nav_env import STATE_LAYOUT as S
from mine_nav_env import Command, MineNavEnv, generate

LEFT, STRAIGHT, RIGHT = range(L.size)[L.command]


def _obs(command: int, **values: float) -> np.ndarray:
    obs = np.zeros(L.size, dtype=np.float32)
    obs[range(L.size)[L.command][command]] = 1.0
    for name, v in values.items():
        obs[getattr(L, name)] = v
    return obs


def test_the_mirror_image_swaps_the_sides_negates_the_angles_and_keeps_the_rest() -> None:
    obs = _obs(0, left_valid=1.0, left_distance=0.1, right_distance=0.2, left_angle=0.3, right_angle=-0.1, width=0.15)
    obs[L.centre_offset], obs[L.branch_bearing], obs[L.speed], obs[L.branch_range] = 0.05, 0.4, 0.6, 0.5
    m = mirror_edges(obs)
    assert (m[L.left_valid], m[L.right_valid], m[L.left_distance], m[L.right_distance]) == (0.0, 1.0, 0.2, 0.1)
    assert m[L.left_angle] == pytest.approx(0.1) and m[L.right_angle] == pytest.approx(-0.3)
    assert m[L.centre_offset] == pytest.approx(-0.05) and m[L.branch_bearing] == pytest.approx(-0.4)
    assert (m[L.width], m[L.speed], m[L.branch_range]) == (obs[L.width], obs[L.speed], obs[L.branch_range])
    assert (m[LEFT], m[STRAIGHT], m[RIGHT]) == (0.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="24-value edges observation"):
        mirror_edges(np.zeros(16))


@settings(max_examples=50, deadline=None)
@given(arrays(np.float32, st.sampled_from([(L.size,), (3, L.size)]), elements=st.floats(-1, 1, width=32)))
def test_the_mirror_of_the_mirror_is_the_observation(obs: np.ndarray) -> None:
    np.testing.assert_array_equal(mirror_edges(mirror_edges(obs)), obs)


def _mirrored(scenario: mine_nav_env.Scenario) -> mine_nav_env.Scenario:
    """The scenario reflected in y -> -y (its junctions' commands swapped)."""
    swap = {Command.LEFT: Command.RIGHT, Command.RIGHT: Command.LEFT, Command.STRAIGHT: Command.STRAIGHT}

    def flip(points: np.ndarray) -> np.ndarray:
        return np.asarray(points, dtype=float) * [1.0, -1.0]

    junctions = tuple(
        dataclasses.replace(
            j,
            command=swap[j.command],
            centre=(j.centre[0], -j.centre[1]),
            heading=-j.heading,
            branches=tuple(dataclasses.replace(b, angle=-b.angle) for b in j.branches),
        )
        for j in scenario.junctions
    )
    x, y, h = scenario.start
    return dataclasses.replace(
        scenario, walls=tuple(flip(w) for w in scenario.walls), route=flip(scenario.route), start=(x, -y, -h),
        junctions=junctions,
    )  # fmt: skip


def test_the_env_is_mirror_symmetric_a_left_turn_driven_mirrored_is_the_right_turn() -> None:
    """The oracle's left turn and its steering mirrored on the mirror-image roadway (smooth walls,
    no range noise, no start noise): the poses are each other's mirror image to the millimetre,
    and the observations are each other's ``mirror_edges`` in most steps (the detector's RANSAC
    draws its own samples, so some steps differ)."""
    rng = np.random.default_rng(7001)
    config = MineNavEnv().config
    scenario = next(
        s for s in (generate("intersection", rng, config.roadway) for _ in range(20)) if s.junctions[0].command == 0
    )
    scenario = dataclasses.replace(scenario, roughness=None)
    quiet = {"lidar": {"range_sigma": 0.0}, "task": {"start_lateral_noise": 0.0, "start_heading_noise_deg": 0.0}}
    left, right = MineNavEnv(scenario=scenario, **quiet), MineNavEnv(scenario=_mirrored(scenario), **quiet)
    oracle = OracleFollower.for_env(left)
    (obs_l, info_l), (obs_r, info_r) = left.reset(seed=1), right.reset(seed=1)
    oracle.reset()
    close, steps = 0, 0
    while True:
        close += np.abs(obs_l - mirror_edges(obs_r)).max() < 0.02
        steps += 1
        action = oracle.act_info(obs_l, info_l)
        obs_l, _, term_l, trunc_l, info_l = left.step(action)
        obs_r, _, term_r, trunc_r, info_r = right.step(action * np.float32([-1.0, 1.0]))
        x, y, h = info_l["pose"]
        assert info_r["pose"] == pytest.approx((x, -y, -h), abs=1e-3)
        if term_l or trunc_l:
            break
    assert info_l["success"] and info_r["success"] and (term_r or trunc_r)
    assert close >= 0.7 * steps


def test_the_latch_goes_up_at_the_mirrored_turn_and_stays_up_until_the_other_turn() -> None:
    latch = MirrorLatch("right")
    assert latch.show(_obs(1, left_angle=0.3))[L.left_angle] == pytest.approx(0.3) and not latch.up
    shown = latch.show(_obs(2, left_angle=0.3))
    assert latch.up and shown[LEFT] == 1.0 and shown[L.right_angle] == pytest.approx(-0.3)
    assert latch.act(np.float32([0.5, 0.2])).tolist() == [-0.5, pytest.approx(0.2)]
    latch.show(_obs(1))  # the junction's centre passed, mid-turn: still mirrored
    assert latch.up
    latch.show(_obs(0))
    assert not latch.up and latch.act(np.float32([0.5, 0.2])).tolist() == [0.5, pytest.approx(0.2)]
    latch.show(_obs(2))
    latch.reset()
    assert not latch.up
    with pytest.raises(ValueError, match=r"valid options: \['none', 'left', 'right'\]"):
        MirrorLatch("up")
    with pytest.raises(ValueError, match="needs a turn to mirror"):
        MirrorLatch("none")


def test_behind_the_mirror_a_right_turn_is_a_left_one_until_the_next_left() -> None:
    rng = np.random.default_rng(7003)
    config = MineNavEnv().config
    scenario = next(
        s for s in (generate("intersection", rng, config.roadway) for _ in range(20)) if s.junctions[0].command == 2
    )
    env = CommandMirror(MineNavEnv(scenario=scenario), "right")
    obs, info = env.reset(seed=0)
    assert obs[LEFT] == 1.0 and info["route_command"] == Command.RIGHT
    oracle = OracleFollower.for_env(env.unwrapped)
    oracle.reset()
    raw = info
    while True:
        # the oracle drives the roadway as it is; through the wrapper its steering is mirrored back
        action = oracle.act_info(None, raw) * np.float32([-1.0, 1.0])
        obs, _, terminated, truncated, raw = env.step(action)
        assert env.latch.up and obs[RIGHT] == 0.0
        if terminated or truncated:
            break
    assert raw["success"]
    with pytest.raises(ValueError, match="24-value edges observation"):
        CommandMirror(gym.make("MineNav-v1"))


def test_a_mirror_that_starts_up_shows_a_straight_run_mirrored_on_about_that_share_of_episodes() -> None:
    scenario = generate("straight", np.random.default_rng(0), MineNavEnv().config.roadway)
    plain, wrapped = MineNavEnv(scenario=scenario), CommandMirror(MineNavEnv(scenario=scenario), "right", 0.3)
    ups = []
    for seed in range(200):
        obs, _ = wrapped.reset(seed=seed)
        ups.append(wrapped.latch.up)
        seen = plain.reset(seed=seed)[0]
        np.testing.assert_array_equal(obs, mirror_edges(seen) if wrapped.latch.up else seen)
        # the coin is the env's generator's (as Gymnasium's StickyAction draws), so only reset is compared;
        # through the mirror the policy's steering turns the loader its own way
        assert wrapped.step(np.float32([0.8, 0.5]))[0][L.articulation] > 0.0
    assert 0.2 < np.mean(ups) < 0.4  # binomial(200, 0.3): 4.6 standard deviations either side
    down = CommandMirror(MineNavEnv(scenario=scenario), "right")
    assert not any(down.reset(seed=seed) and down.latch.up for seed in range(20))
    with pytest.raises(ValueError, match="probability, 0-1"):
        CommandMirror(MineNavEnv(scenario=scenario), "right", 1.5)
    with pytest.raises(ValueError, match="needs a mirror_turn"):
        PPOConfig(mirror_start_up=0.5)


class _LeftIsOne:
    """A stand-in network: steers by the left-command flag it sees."""

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        return np.float32([obs[LEFT], 0.0]), None


def test_a_mirrored_policy_drives_through_its_mirror_and_a_plain_one_does_not() -> None:
    mirrored = LoadedPolicy(_LeftIsOne(), None, {"ppo": {"mirror_turn": "right"}}).driver()
    plain = LoadedPolicy(_LeftIsOne(), None, {"ppo": {}}).driver()
    for driver in (mirrored, plain):
        driver.reset()
    assert mirrored.act(_obs(2))[0] == -1.0 and plain.act(_obs(2))[0] == 0.0
    assert mirrored.act(_obs(0))[0] == 1.0 and plain.act(_obs(0))[0] == 1.0


class _ScanLeftIsOne:
    """A stand-in scan network: steers by the left-command flag at the end of the scan's state."""

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        return np.float32([obs[S.command.start - S.size], 0.0]), None


def test_a_mirrored_scan_policy_reads_its_command_at_the_end_of_the_scan() -> None:
    driver = LoadedPolicy(_ScanLeftIsOne(), None, {"observation": "scan", "ppo": {"mirror_turn": "right"}}).driver()
    driver.reset()
    assert driver.act(_scan_obs([0.5] * 8, speed=0.0, articulation=0.0, command=2))[0] == -1.0
    driver.act(_scan_obs([0.5] * 8, speed=0.0, articulation=0.0, command=1))
    assert driver.mirror.up  # straight on leaves the mirror up
    assert driver.act(_scan_obs([0.5] * 8, speed=0.0, articulation=0.0, command=0))[0] == 1.0
    with pytest.raises(ValueError, match="not 'both'"):
        MirrorLatch("right", "both")


def test_mirror_turn_is_checked_where_it_is_set(tmp_path: Path) -> None:
    assert PPOConfig(mirror_turn="left").mirror_turn.value == "left"
    with pytest.raises(ValueError, match=r"PPOConfig\.mirror_turn.*valid options: \['none', 'left', 'right'\]"):
        PPOConfig(mirror_turn="both")
    with pytest.raises(ValueError, match="not a residual"):
        TrainingWrappers(residual=ResidualConfig(), mirror_turn="right")
    with pytest.raises(ValueError, match="DAgger's teacher labels the roadway unmirrored"):
        train(out_dir=tmp_path, config=PPOConfig(mirror_turn="right"), pretrain=DaggerConfig())


def _scan_obs(ranges: list[float], speed: float, articulation: float, command: int) -> np.ndarray:
    state = np.zeros(S.size, dtype=np.float32)
    state[S.speed], state[S.articulation], state[S.command.start + command] = speed, articulation, 1.0
    return np.concatenate([np.float32(ranges), state])


def test_the_scan_mirror_reverses_the_ranges_negates_the_articulation_and_swaps_the_turns() -> None:
    m = mirror_scan(_scan_obs([0.1, 0.2, 0.3, 0.9], speed=0.5, articulation=0.25, command=0))
    np.testing.assert_array_equal(m, _scan_obs([0.9, 0.3, 0.2, 0.1], speed=0.5, articulation=-0.25, command=2))
    straight = _scan_obs([0.4], speed=0.1, articulation=0.0, command=1)
    np.testing.assert_array_equal(mirror_scan(straight), straight)
    with pytest.raises(ValueError, match="ranges followed by the 5 state values"):
        mirror_scan(np.zeros(S.size))


@settings(max_examples=50, deadline=None)
@given(
    st.integers(1, 40).flatmap(
        lambda n: arrays(
            np.float32, st.sampled_from([(n + S.size,), (2, n + S.size)]), elements=st.floats(-1, 1, width=32)
        )
    )
)
def test_the_mirror_of_the_mirrored_scan_is_the_scan(obs: np.ndarray) -> None:
    np.testing.assert_array_equal(mirror_scan(mirror_scan(obs)), obs)


def test_the_scan_is_mirror_symmetric_and_its_latch_reads_the_command_at_its_end() -> None:
    """The loader at the same pose in a roadway and in its mirror image (smooth walls, no range
    noise): each scan is the other's ``mirror_scan``; behind the latch a right turn reads as left."""
    rng = np.random.default_rng(7003)
    config = MineNavEnv().config
    scenario = next(
        s for s in (generate("intersection", rng, config.roadway) for _ in range(20)) if s.junctions[0].command == 2
    )
    scenario = dataclasses.replace(scenario, roughness=None)
    options = {
        "observation": "scan",
        "scan_state": True,
        "lidar": {"range_sigma": 0.0},
        "task": {"start_lateral_noise": 0.0, "start_heading_noise_deg": 0.0},
    }
    right, left = MineNavEnv(scenario=scenario, **options), MineNavEnv(scenario=_mirrored(scenario), **options)
    (obs_r, _), (obs_l, _) = right.reset(seed=1), left.reset(seed=1)
    for _ in range(30):
        np.testing.assert_allclose(mirror_scan(obs_r), obs_l, atol=1e-4)
        obs_r, *_ = right.step(np.float32([0.3, 0.5]))
        obs_l, *_ = left.step(np.float32([-0.3, 0.5]))
    env = CommandMirror(MineNavEnv(scenario=scenario, **options), "right")
    shown, info = env.reset(seed=1)
    assert info["route_command"] == Command.RIGHT and env.latch.up
    np.testing.assert_array_equal(shown, mirror_scan(right.reset(seed=1)[0]))
    assert shown[-S.size + S.command.start] == 1.0
    with pytest.raises(ValueError, match="scan with scan_state=True"):
        CommandMirror(MineNavEnv(scenario=scenario, observation="scan"))


def test_the_open_side_mirror_shows_the_roomier_half_of_the_scan_on_the_unmirrored_side() -> None:
    roomy_right, roomy_left = [0.9, 0.9, 0.9, 0.5, 0.2, 0.2, 0.2], [0.2, 0.2, 0.2, 0.5, 0.9, 0.9, 0.9]
    latch = MirrorLatch("right", "scan", "open_side")
    shown = latch.show(_scan_obs(roomy_right, speed=0.0, articulation=0.1, command=1))
    assert latch.up and shown[:7].tolist() == pytest.approx(roomy_left)
    assert latch.act(np.float32([0.5, 0.2])).tolist() == [-0.5, pytest.approx(0.2)]
    latch.show(_scan_obs(roomy_left, speed=0.0, articulation=0.1, command=1))
    assert not latch.up
    latch.show(_scan_obs(roomy_left, speed=0.0, articulation=0.0, command=2))
    assert latch.up  # a turn command sets the mirror whatever the scan
    left_handed = MirrorLatch("left", "scan", "open_side")
    left_handed.show(_scan_obs(roomy_left, speed=0.0, articulation=0.0, command=1))
    assert left_handed.up
    plain = MirrorLatch("right", "scan")
    plain.show(_scan_obs(roomy_right, speed=0.0, articulation=0.0, command=1))
    assert plain.straight is MirrorStraight.LATCH and not plain.up
    with pytest.raises(ValueError, match="needs the 'scan' observation"):
        MirrorLatch("right", "edges", "open_side")
    with pytest.raises(ValueError, match=r"mirror_straight.*valid options: \['latch', 'open_side'\]"):
        MirrorLatch("right", "scan", "roomy")
    driver = LoadedPolicy(
        _ScanLeftIsOne(), None, {"observation": "scan", "ppo": {"mirror_turn": "right", "mirror_straight": "open_side"}}
    ).driver()
    driver.reset()
    driver.act(_scan_obs(roomy_right, speed=0.0, articulation=0.0, command=1))
    assert driver.mirror.up


def test_with_a_margin_the_open_side_changes_hand_only_when_the_other_half_is_clearly_roomier() -> None:
    # (R - L) / (R + L) of these seven-beam scans (beams right to left, the middle one ahead): +0.1, -0.1, -0.3
    slightly_right, slightly_left = [0.55, 0.55, 0.55, 0.5, 0.45, 0.45, 0.45], [0.45, 0.45, 0.45, 0.5, 0.55, 0.55, 0.55]
    clearly_left = [0.35, 0.35, 0.35, 0.5, 0.65, 0.65, 0.65]
    latch = MirrorLatch("right", "scan", "open_side", margin=0.2)
    straight = lambda ranges: _scan_obs(ranges, speed=0.0, articulation=0.0, command=1)  # noqa: E731
    latch.show(straight(slightly_right))
    assert latch.up, "the episode's first choice takes the roomier half"
    latch.show(straight(slightly_left))
    assert latch.up, "0.1 roomier on the left is within the margin"
    latch.show(straight(clearly_left))
    assert not latch.up
    latch.show(straight(slightly_right))
    assert not latch.up
    latch.reset()
    latch.show(_scan_obs(slightly_left, speed=0.0, articulation=0.0, command=2))
    latch.show(straight(slightly_left))
    assert latch.up, "after a right turn the mirror holds until the left is clearly roomier"
    plain = MirrorLatch("right", "scan", "open_side")
    plain.show(straight(slightly_right))
    plain.show(straight(slightly_left))
    assert not plain.up
    with pytest.raises(ValueError, match="margin is a share of the scan's summed ranges, 0-1"):
        MirrorLatch("right", "scan", "open_side", margin=1.5)
    with pytest.raises(ValueError, match="a mirror margin is for mirror_straight='open_side'"):
        MirrorLatch("right", "scan", margin=0.1)
    with pytest.raises(ValueError, match="mirror_margin is for mirror_straight='open_side'"):
        PPOConfig(mirror_turn="right", mirror_margin=0.1)
    driver = LoadedPolicy(
        _ScanLeftIsOne(),
        None,
        {"observation": "scan", "ppo": {"mirror_turn": "right", "mirror_straight": "open_side", "mirror_margin": 0.2}},
    ).driver()
    assert driver.mirror.margin == 0.2


def test_at_the_end_of_every_turn_the_open_side_mirror_stays_as_the_turn_left_it() -> None:
    """The command turns straight on mid-turn; the open-side mirror must not flip the world there.
    The oracle drives twenty intersections (ten or more with a turn), the scan's two mirrors side by
    side, on v3's roadways, whose junction turns all lie on an arc one drift width in radius."""
    env = gym.make("MineNav-v3", observation="scan", scan_state=True, scenario="intersection")
    oracle = OracleFollower.for_env(env)
    n_turns = 0
    for seed in range(7000, 7020):
        obs, info = env.reset(seed=seed)
        oracle.reset()
        latch, open_side = MirrorLatch("right", "scan"), MirrorLatch("right", "scan", "open_side")
        with_margin = MirrorLatch("right", "scan", "open_side", margin=0.05)
        since_turn = None
        while True:
            command = int(np.argmax(obs[-S.size :][S.command]))
            latch.show(obs)
            open_side.show(obs)
            with_margin.show(obs)
            if command != 1:
                since_turn = 0
            elif since_turn is not None and since_turn < 50:  # 5 s on from the junction's centre
                assert open_side.up == latch.up == with_margin.up, (seed, since_turn)
                since_turn += 1
                n_turns += since_turn == 50
            obs, _, terminated, truncated, info = env.step(oracle.act_info(obs, info))
            if terminated or truncated:
                break
        assert info["success"]
    assert n_turns >= 10


def test_mirror_straight_is_checked_where_it_is_set() -> None:
    assert PPOConfig(mirror_turn="right", mirror_straight="open_side").mirror_straight is MirrorStraight.OPEN_SIDE
    with pytest.raises(ValueError, match="mirror_straight needs a mirror_turn"):
        PPOConfig(mirror_straight="open_side")
    with pytest.raises(ValueError, match="mirror_start_up is for mirror_straight='latch'"):
        PPOConfig(mirror_turn="right", mirror_straight="open_side", mirror_start_up=0.5)
    wrapped = TrainingWrappers(mirror_turn="right", mirror_straight="open_side").wrap(
        gym.make(mine_nav_env.ENV_ID, observation="scan", scan_state=True)
    )
    assert wrapped.latch.straight is MirrorStraight.OPEN_SIDE
