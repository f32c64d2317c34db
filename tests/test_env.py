import math
import pickle
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env, data_equivalence
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from stable_baselines3.common.vec_env import SubprocVecEnv

import mine_nav_env
from agents import OracleFollower
from mine_nav_env import EDGE_LAYOUT as E
from mine_nav_env import ENV_ID, FAMILIES, MineNavEnv, Scenario


@pytest.mark.parametrize("observation", ["edges", "scan", "both"])
def test_check_env_every_observation_mode_without_warnings(observation: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(ENV_ID, observation=observation, scan_beams=90)
        check_env(env.unwrapped)
        sb3_check_env(MineNavEnv(observation=observation, scan_beams=90), warn=True)


def test_spaces() -> None:
    env = MineNavEnv(observation="scan")
    assert env.observation_space.shape == (541,)
    assert MineNavEnv(observation="scan", scan_beams=60).observation_space.shape == (60,)
    assert MineNavEnv().observation_space.shape == (24,)
    assert MineNavEnv(version=1).observation_space.shape == MineNavEnv(branch=False).observation_space.shape == (16,)
    assert env.action_space.shape == (2,)


def test_with_options_changes_only_the_fields_given() -> None:
    from mine_nav_env import EnvConfig

    base = EnvConfig.from_options({"vehicle": {"width": 2.5}})
    changed = base.with_options({"vehicle": {"max_speed": 2.0}, "steering": "angle"})
    assert (changed.vehicle.max_speed, changed.vehicle.width, changed.steering.value) == (2.0, 2.5, "angle")
    assert changed.lidar == base.lidar and base.vehicle.max_speed == 4.0
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['wheels'\]; valid options: \['observation'"):
        base.with_options({"wheels": 6})
    with pytest.raises(ValueError, match=r"VehicleConfig: unknown option\(s\) \['top_speed'\]"):
        base.with_options({"vehicle": {"top_speed": 2.0}})


def test_scan_state_appends_the_edges_state_and_command_to_the_scan() -> None:
    env = MineNavEnv(scenario="intersection", observation="both", scan_state=True, scan_beams=90)
    assert env.observation_space["scan"].shape == (95,)
    assert list(env.observation_space["scan"].low[-6:]) == [0, -1, -1, 0, 0, 0]
    plain = MineNavEnv(scenario="intersection", observation="both", scan_beams=90)
    obs, _ = env.reset(seed=5)
    ref, _ = plain.reset(seed=5)
    for _ in range(25):
        assert env.observation_space.contains(obs)
        np.testing.assert_array_equal(obs["scan"][:90], ref["scan"])  # the ranges are unchanged
        np.testing.assert_array_equal(obs["scan"][90:], obs["edges"][E.speed : E.command.stop])
        obs, *_ = env.step(np.array([0.3, 0.6], dtype=np.float32))
        ref, *_ = plain.step(np.array([0.3, 0.6], dtype=np.float32))
    assert obs["scan"][90] > 0.2 and obs["scan"][91] > 0.05  # moving, articulated left
    assert obs["scan"][92:].sum() == 1.0  # a one-hot command
    assert MineNavEnv(observation="scan", scan_state=True).observation_space.shape == (546,)
    with pytest.raises(ValueError, match="scan_state must be True or False"):
        MineNavEnv(scan_state=1)


def _rollout(env: gym.Env, seed: int, n: int = 40) -> list[tuple]:
    """Every observation, reward, terminated, truncated and info of a random-action drive with resets."""
    obs, info = env.reset(seed=seed)
    out: list[tuple] = [(obs, info)]
    act_rng = np.random.default_rng(123)
    for _ in range(n):
        step = env.step(act_rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


@pytest.mark.parametrize("observation", ["edges", "scan", "both"])
def test_same_seed_bitwise_identical(observation: str) -> None:
    a = _rollout(MineNavEnv(observation=observation, scenario="mixed"), 5)
    b = _rollout(MineNavEnv(observation=observation, scenario="mixed"), 5)
    assert len(a) == len(b) and all(data_equivalence(x, y, exact=True) for x, y in zip(a, b, strict=True))
    c = _rollout(MineNavEnv(observation=observation, scenario="mixed"), 6)
    assert not all(data_equivalence(x, y) for x, y in zip(a, c, strict=False)), "another seed, another drive"


def test_pickle_round_trip_continues_the_episode() -> None:
    # pymunk rebuilds the space on unpickling (solver order may differ): equal to rounding
    env = MineNavEnv(scenario="turn")
    env.reset(seed=3)
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(30):
        a = np.array([0.3, 0.5], dtype=np.float32)
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        np.testing.assert_allclose(o1, o2, atol=1e-5)
        assert r1 == pytest.approx(r2, abs=1e-9)


@pytest.mark.slow
def test_async_vector_env_and_subproc() -> None:
    venv = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="async", scenario="straight")
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (2, 24)
    obs, rew, _term, _trunc, info = venv.step(np.zeros((2, 2), np.float32))
    assert np.isfinite(rew).all() and "lateral_error" in info
    venv.close()
    sub = SubprocVecEnv([lambda: MineNavEnv(scenario="straight") for _ in range(2)])
    obs = sub.reset()
    obs, rew, _done, infos = sub.step(np.zeros((2, 2), np.float32))
    assert obs.shape == (2, 24) and len(infos) == 2
    sub.close()


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.0]), np.array([0.0, np.inf]), np.zeros(3), [[0.0, 0.0]], "go"])
def test_bad_action_raises_and_leaves_state(bad: object) -> None:
    env = MineNavEnv(scenario="straight")
    env.reset(seed=0)
    env.step(np.array([0.2, 0.5], dtype=np.float32))
    before = env.unwrapped._world.vehicle.pose(), env.np_random.bit_generator.state
    with pytest.raises(ValueError, match="action"):
        env.step(bad)
    after = env.unwrapped._world.vehicle.pose(), env.np_random.bit_generator.state
    assert before == after


def test_render_frame_shape_and_not_blank() -> None:
    env = gym.make(ENV_ID, scenario="intersection", render_mode="rgb_array")
    env.reset(seed=1)
    env.step(np.array([0.0, 0.5], dtype=np.float32))
    frame = env.render()
    assert frame.shape == (600, 600, 3) and frame.dtype == np.uint8
    colours = np.unique(frame.reshape(-1, 3), axis=0)
    assert len(colours) > 4, "walls, bodies, points and edges are drawn"
    env.close()


def test_scenario_file_list_and_reset_option(drift_file) -> None:
    env = MineNavEnv(scenario=[str(drift_file(length=50)), "turn"])
    names = set()
    for seed in range(8):
        env.reset(seed=seed)
        names.add(env.scenario.name)
    assert names == {"drift", "turn"}
    env.reset(seed=0, options={"scenario": "stope"})
    assert env.scenario.name == "stope"


def test_bad_options_list_valid_ones() -> None:
    with pytest.raises(ValueError, match="valid options"):
        MineNavEnv(wheels=6)
    with pytest.raises(ValueError, match=r"valid options: \['edges', 'scan', 'both'\]"):
        MineNavEnv(observation="camera")
    with pytest.raises(ValueError, match="unknown option"):
        MineNavEnv(lidar={"beams": 5})
    with pytest.raises(ValueError, match="neither a family"):
        MineNavEnv(scenario="moon")
    with pytest.raises(ValueError, match="render_mode"):
        MineNavEnv(render_mode="pdf")
    with pytest.raises(ValueError, match="scan_beams"):
        MineNavEnv(scan_beams=0)
    for substeps in (0, 101, 2.0, True):
        with pytest.raises(ValueError, match=r"PhysicsConfig.substeps must be an integer in \[1, 100\]"):
            MineNavEnv(physics={"substeps": substeps})


def test_info_ground_truth_and_goal(drift_file) -> None:
    env = MineNavEnv(
        scenario=str(drift_file(length=50)), task={"start_lateral_noise": 0.0, "start_heading_noise_deg": 0.0}
    )
    obs, info = env.reset(seed=0)
    # sensor 4 m ahead of the joint on the centreline: walls 2.5 m either side, parallel
    assert info["true_left_distance"] == pytest.approx(2.5) and info["true_right_distance"] == pytest.approx(2.5)
    assert info["true_left_angle"] == pytest.approx(0.0, abs=1e-9)
    assert info["clearance"] == pytest.approx(2.5 - 2.7 / 2, abs=1e-6), "centred 2.7 m loader in a 5 m drift"
    assert obs[E.left_valid] == 1.0 and obs[E.right_valid] == 1.0, "both edges detected"
    assert obs[E.left_distance] * 20 == pytest.approx(2.5, abs=0.05)
    assert obs[E.right_distance] * 20 == pytest.approx(2.5, abs=0.05)
    total = 0.0
    for _ in range(400):
        obs, _r, term, trunc, info = env.step(np.array([0.0, 1.0], dtype=np.float32))
        total += info["reward_terms"]["progress"]
        if term or trunc:
            break
    assert info["success"] and not info["collision"]
    assert info["reward_terms"]["goal"] == 1.0
    assert total == pytest.approx(info["progress"], abs=1e-6)


def test_stall_truncates_and_is_priced_once(drift_file) -> None:
    """Standing still: truncated at ``task.stall_time``, the ``stall`` term 1 on that step only,
    weighted by ``reward.stall`` (0 by default)."""
    for weight in (0.0, 20.0):
        env = MineNavEnv(scenario=str(drift_file(length=50)), task={"stall_time": 3.0}, reward={"stall": weight})
        env.reset(seed=0)
        stop = np.array([0.0, -1.0], dtype=np.float32)
        steps = [env.step(stop) for _ in range(30)]
        ends = [i for i, (_, _, term, trunc, _) in enumerate(steps) if term or trunc]
        assert ends == [29], "3 s at 10 Hz: the 30th step truncates"
        *_, term, trunc, info = steps[29]
        assert trunc and not term and info["stalled"]
        assert [s[4]["reward_terms"]["stall"] for s in steps] == [0.0] * 29 + [1.0]
        others = sum(-w * info["reward_terms"][k] for k, w in (("lateral", 0.1), ("heading", 0.1), ("effort", 0.02)))
        assert steps[29][1] == pytest.approx(others - weight + info["reward_terms"]["progress"], abs=1e-9)


def test_no_tunnelling_at_top_speed(tmp_path: Path, drift_fields) -> None:
    data = dict(drift_fields(), route=[[0, 0], [80, 0]])
    data["walls"] = [[[-8, 2.5], [100, 2.5]], [[-8, -2.5], [100, -2.5]], [[30, -3], [30, 3]], [[-8, -2.5], [-8, 2.5]]]
    p = tmp_path / "wall.yaml"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(mine_nav_env.ScenarioError, match="crosses a wall"):
        MineNavEnv(scenario=str(p))
    data["route"] = [[0, 0], [29, 0]]  # the goal lies beyond what the front end can reach
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(mine_nav_env.ScenarioError, match="ends where the loader cannot stop"):
        MineNavEnv(scenario=str(p))
    # so drive that roadway as a Scenario, which the env takes without a file's checks
    unreachable = Scenario(
        tuple(np.array(w, float) for w in data["walls"]), np.array(data["route"], float), (0.0, 0.0, 0.0)
    )
    env = MineNavEnv(
        scenario=unreachable, task={"start_lateral_noise": 0.0, "start_heading_noise_deg": 0.0, "goal_tolerance": 0.01}
    )
    env.reset(seed=0)
    top = 0.0
    for _ in range(200):
        _, _, term, _, info = env.step(np.array([0.0, 1.0], dtype=np.float32))
        top = max(top, info["speed"])
        front_tip = info["pose"][0] + env.config.vehicle.front_overhang
        assert front_tip < 30.0 + 0.2, "never passes through the wall"
        if term:
            break
    assert info["collision"]
    assert top == pytest.approx(4.0, abs=0.05), "it hit the wall at top speed"


@given(
    family=st.sampled_from(FAMILIES),
    seed=st.integers(0, 2**16),
    actions=st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=5, max_size=40),
)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_random_actions_all_families_stay_in_space(family: str, seed: int, actions: list) -> None:
    env = MineNavEnv(scenario=family, observation="both", scan_beams=64)
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    for a in actions:
        obs, r, term, trunc, _info = env.step(np.array(a, dtype=np.float32))
        assert env.observation_space.contains(obs)
        assert math.isfinite(r)
        if term or trunc:
            break


def _tight_turn(radius: float = 8.0, angle_deg: float = 100.0, half: float = 2.5) -> Scenario:
    """A 5 m drift: 20 m straight, a left arc of ``radius`` through ``angle_deg``, 25 m straight."""
    pts = [(x, 0.0) for x in np.arange(-10.0, 20.0, 0.5)]
    pts += [
        (20.0 + radius * math.sin(t), radius - radius * math.cos(t))
        for t in np.linspace(0, math.radians(angle_deg), 60)
    ]
    h, (ex, ey) = math.radians(angle_deg), pts[-1]
    pts += [(ex + d * math.cos(h), ey + d * math.sin(h)) for d in np.arange(0.5, 25.0, 0.5)]
    c = np.array(pts)
    t = np.gradient(c, axis=0)
    n = np.column_stack([-t[:, 1], t[:, 0]]) / np.linalg.norm(t, axis=1, keepdims=True)
    return Scenario(
        (c + half * n, c - half * n), c[20:], (float(c[20, 0]), 0.0, 0.0), name="tight_turn", width=2 * half
    )


@pytest.mark.parametrize("gate", ["sensor", "tracked"])
def test_tracked_gate_keeps_both_edges_through_a_tight_turn(gate: str) -> None:
    # the oracle drives the same path either way; only what the detector reports differs
    env = gym.make(
        ENV_ID, scenario=_tight_turn(), tracking={"gate": gate},
        task={"start_lateral_noise": 0.0, "start_heading_noise_deg": 0.0},
    )  # fmt: skip
    oracle = OracleFollower.for_env(env)
    obs, info = env.reset(seed=0)
    oracle.reset()
    both, angle_error = [], []
    while True:
        obs, _, term, trunc, info = env.step(oracle.act_info(obs, info))
        if 20.0 < info["progress"] < 20.0 + 8.0 * math.radians(100.0):  # on the arc
            both.append(obs[E.left_valid] > 0.5 and obs[E.right_valid] > 0.5)
            if obs[E.left_valid] > 0.5:
                angle_error.append(abs(obs[E.left_angle] * math.pi / 2 - info["true_left_angle"]))
        if term or trunc:
            break
    assert info["success"]
    if gate == "tracked":
        assert np.mean(both) > 0.9 and np.median(angle_error) < math.radians(4.0)
    else:  # the wall beside the loader turns past the 20 deg gate: edges are lost a third of the arc
        assert np.mean(both) < 0.8


def test_tracking_option_validates() -> None:
    with pytest.raises(ValueError, match=r"\['sensor', 'tracked'\]"):
        gym.make(ENV_ID, tracking={"gate": "vehicle"})
    with pytest.raises(ValueError, match="valid options"):
        gym.make(ENV_ID, tracking={"gate": "sensor", "limit": 3})


def test_gymnasiums_own_vector_envs_batch_the_info_at_junctions() -> None:
    venv = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="sync", scenario="multi_intersection")
    _, info = venv.reset(seed=0)
    assert info["true_openings"].shape == (3, 8, 7)
    for _ in range(30):
        _, _, _, _, info = venv.step(np.tile(np.float32([0.0, 0.2]), (3, 1)))
    assert info["true_openings"].shape == (3, 8, 7) and info["true_openings"][:, :, 0].any()
    venv.close()


def test_the_docstring_is_the_spec_with_the_generated_layout_table() -> None:
    import inspect

    doc = inspect.getdoc(MineNavEnv)
    assert "{edges_table}" not in doc
    assert "\n  13-15 command             0   1   next junction's command" in doc, "the table sits under its list item"
    assert "\n  16    branch_valid        0   1   1: an opening on the commanded side" in doc, "v2's fields follow"
    for heading in ("**Action space**", "**Observation space**", "**Reward**", "**Version history**"):
        assert f"\n{heading}" in doc, f"{heading} starts a paragraph at the docstring's own indentation"


def _drift(width: float) -> Scenario:
    h = width / 2.0
    return mine_nav_env.scenario_from_dict(
        {"name": "tight", "walls": [[[-12, h], [60, h], [60, -h], [-12, -h], [-12, h]]], "route": [[0, 0], [50, 0]]}
    )


def test_v1_starts_within_the_footprints_clearance_in_a_drift_half_a_metre_wider_than_the_loader() -> None:
    """A 3.2 m drift leaves the 2.7 m loader 0.25 m a side: v0's start noise (+-0.4 m, +-5 deg)
    puts it on a wall in most episodes, v1 never; where it can, v1 keeps some of the noise."""
    tight = _drift(mine_nav_env.VehicleConfig().width + 0.5)
    starts = {}
    for env_id in ("MineNav-v0", "MineNav-v1"):
        env = gym.make(env_id, scenario=tight).unwrapped
        starts[env_id] = [env.reset(seed=s)[1] for s in range(30)]
    assert sum(info["collision"] for info in starts["MineNav-v0"]) >= 10
    assert not any(info["collision"] for info in starts["MineNav-v1"])
    assert all(info["clearance"] >= 0.1 for info in starts["MineNav-v1"])
    # in a 5 m drift the whole draw fits: the same start as the uniform draw's
    for seed in range(5):
        uniform = gym.make("MineNav-v1", scenario=_drift(5.0), task={"start_noise": "uniform"}).reset(seed=seed)
        assert gym.make("MineNav-v1", scenario=_drift(5.0)).reset(seed=seed)[1]["pose"] == uniform[1]["pose"]
    lateral = [abs(info["lateral_error"]) for info in starts["MineNav-v1"]]
    assert max(lateral) < 0.25 and np.mean(lateral) > 0.0


def test_starts_along_the_route_lie_on_it_at_rest_clear_of_the_walls_and_spread_to_the_goal() -> None:
    """``task.start_along_route=1``: every start in line with the route somewhere short of the
    goal (here a 50 m drift: progress uniform in [0, 42] m), clear, at rest; 0 leaves the start."""
    env = gym.make(mine_nav_env.ENV_ID, scenario=_drift(5.0), task={"start_along_route": 1.0}).unwrapped
    infos = [env.reset(seed=s)[1] for s in range(40)]
    progress = np.array([info["progress"] for info in infos])
    assert progress.max() <= 50.0 - 3.0 - 5.0 + 1e-6 and progress.max() > 30.0 and progress.min() < 12.0
    assert all(abs(i["lateral_error"]) <= 0.4 + 1e-6 and i["speed"] == 0.0 and i["clearance"] >= 0.2 for i in infos)
    assert all(i["pose"][0] == pytest.approx(p, abs=0.45) for i, p in zip(infos, progress, strict=True))
    plain = gym.make(mine_nav_env.ENV_ID, scenario=_drift(5.0)).unwrapped
    assert all(plain.reset(seed=s)[1]["progress"] < 0.5 for s in range(10))
    # in a turn the loader in line with the route may not fit: the start steps back until it does
    turn = gym.make(mine_nav_env.ENV_ID, scenario="turn", task={"start_along_route": 1.0}).unwrapped
    assert not any(turn.reset(seed=s)[1]["collision"] for s in range(40))
    with pytest.raises(ValueError, match=r"TaskConfig\.start_along_route must lie in \[0\.0, 1\.0\]"):
        MineNavEnv(task={"start_along_route": 1.5})


def test_versions_fill_what_is_not_given_and_unknown_ones_raise() -> None:
    v0 = gym.make("MineNav-v0", task={"time_limit": 30.0}).unwrapped.config
    assert v0.task.start_noise is mine_nav_env.StartNoise.UNIFORM and v0.task.time_limit == 30.0
    assert v0.roadway.exit_widening == 0.0 and not v0.roadway.design_width_after_junction
    v5 = gym.make(mine_nav_env.ENV_ID, task={"start_noise": "uniform"}).unwrapped.config
    assert mine_nav_env.ENV_ID == "MineNav-v5" and v5.task.start_noise is mine_nav_env.StartNoise.UNIFORM
    assert v5.roadway.width == (4.0, 7.0) and v5.task.start_clearance == 0.35 and v5.openings.axis_min_share == 0.3
    assert v5.roadway.branch_length == (15.0, 40.0)
    v4 = gym.make("MineNav-v4").unwrapped.config
    assert v4.roadway.branch_length == 15.0 and v4.roadway.width == (4.0, 7.0)
    v3 = gym.make("MineNav-v3", roadway={"turn_widening": 1.0}).unwrapped.config
    assert v3.roadway.exit_widening == 6.0 and v3.branch and v3.openings.axis_min_share == 0.3
    assert v3.roadway.width == 5.0 and v3.roadway.turn_widening == 1.0 and v3.roadway.bell == 1.0
    assert v3.task.start_clearance == 0.2
    v2 = gym.make("MineNav-v2", openings={"min_width": 4.5}).unwrapped.config
    assert v2.branch and v2.openings.axis_min_share == 0.6 and v2.openings.min_width == 4.5
    v1 = gym.make("MineNav-v1").unwrapped.config
    assert v1.roadway.exit_widening == 6.0 and not v1.branch
    assert gym.make("MineNav-v1", branch=True).unwrapped.config.branch  # a plain field's default gives way too
    assert gym.make_vec("MineNav-v0", num_envs=2).config.roadway.exit_widening == 0.0
    with pytest.raises(ValueError, match=r"valid versions: \[0, 1, 2, 3, 4, 5\]"):
        MineNavEnv(version=7)
    with pytest.raises(ValueError, match="valid options: \\['uniform', 'clear'\\]"):
        MineNavEnv(task={"start_noise": "wide"})
    with pytest.raises(ValueError, match="branch must be True or False"):
        MineNavEnv(branch="yes")
    with pytest.raises(ValueError, match=r"OpeningsConfig\.ahead_angle_deg must lie in"):
        MineNavEnv(openings={"ahead_angle_deg": 95.0})
    with pytest.raises(RuntimeError, match="MineNav-v0: call reset"):
        MineNavEnv(version=0).step(np.zeros(2))


def test_v1_places_the_joint_exactly_at_a_turned_start_and_v0_kept_its_offset(tmp_path: Path) -> None:
    """A drift along y (start heading 90 deg): v1's joint is at the start, v0 put it metres off."""
    spec = {"walls": [[[2.5, -12], [2.5, 60], [-2.5, 60], [-2.5, -12], [2.5, -12]]], "route": [[0, 0], [0, 50]]}
    path = tmp_path / "north.yaml"
    path.write_text(yaml.safe_dump(spec))
    poses = {}
    for env_id in ("MineNav-v0", "MineNav-v1"):
        env = gym.make(env_id, scenario=str(path), task={"start_lateral_noise": 0.0, "start_heading_noise_deg": 0.0})
        poses[env_id] = env.reset(seed=0)[1]["pose"]
    np.testing.assert_allclose(poses["MineNav-v1"], (0.0, 0.0, math.pi / 2), atol=1e-12)
    assert math.dist(poses["MineNav-v0"][:2], (0.0, 0.0)) > 1.0


def test_a_steering_time_constant_turns_the_joint_in_proportion_to_its_error() -> None:
    import math

    tau = 0.5
    env = MineNavEnv(scenario="straight", steering="angle", steering_time_constant=tau)
    info = env.reset(seed=0)[1]
    rate = env.config.vehicle.max_articulation_rate
    command = math.radians(3.0) / env.config.vehicle.max_articulation  # 3 deg: 6 deg/s at tau, within the limit
    for _ in range(20):
        error = command * env.config.vehicle.max_articulation - info["articulation"]
        info = env.step(np.float32([command, -1.0]))[4]
        assert math.sqrt(info["reward_terms"]["effort"]) == pytest.approx(abs(error) / (tau * rate), rel=0.05, abs=0.01)
    # closing in as a first-order lag, 2 s after the command
    assert math.radians(2.5) < info["articulation"] < math.radians(3.0)
    for bad in ({"steering_time_constant": 0.5}, {"steering": "angle", "steering_time_constant": 0.0}):
        with pytest.raises(ValueError, match="steering_time_constant"):
            MineNavEnv(**bad)


def test_angle_steering_holds_the_commanded_articulation_within_the_rate_limit() -> None:
    import math

    rate_env = MineNavEnv(scenario="straight", roadway={"width": 6.0})
    angle_env = MineNavEnv(scenario="straight", steering="angle", roadway={"width": 6.0})
    rate_env.reset(seed=0)
    angle_env.reset(seed=0)
    limit = math.radians(angle_env.config.vehicle.max_articulation_rate_deg) * angle_env.config.physics.dt
    target = 0.5 * angle_env.config.vehicle.max_articulation
    last = 0.0
    for k in range(30):
        a = angle_env.step(np.float32([0.5, -0.5]))[4]
        r = rate_env.step(np.float32([1.0, -0.5]))[4]
        if k < 10:  # far from the target: full rate, as the rate env at full command, bitwise
            assert a["articulation"] == r["articulation"] and a["reward_terms"]["effort"] == 1.0
        assert abs(a["articulation"] - last) <= limit * 1.05  # within the rate limit (joint compliance)
        last = a["articulation"]
    assert abs(last - target) < math.radians(0.2)
    assert angle_env.step(np.float32([0.5, -0.5]))[4]["reward_terms"]["effort"] < 1e-3  # held: no effort
    with pytest.raises(ValueError, match=r"steering.*valid options: \['rate', 'angle'\]"):
        MineNavEnv(steering="wheel")
    from agents import OracleFollower, PIDFollower

    with pytest.raises(ValueError, match="needs steering='rate'"):
        PIDFollower.for_env(angle_env)
    with pytest.raises(ValueError, match="needs steering='rate'"):
        OracleFollower.for_env(angle_env)
